"""Reading a mission: YAML text -> schema -> cross-field checks -> Mission, or one MissionError.

    from groundstation.mission import load_mission
    mission = load_mission("mission_files/aero.yaml")      # MissionError (an InputError) if anything is wrong
    mission.drones, mission.phases[0].trigger, mission.clock.dt_s, ...
"""

from __future__ import annotations

import dataclasses
import os
import stat
from pathlib import Path

from groundstation.mission.checks import checked
from groundstation.mission.declarative import SchemaError, build, format_path
from groundstation.mission.errors import MissionError
from groundstation.mission.schema import Mission
from groundstation.mission.yaml_source import YamlProblem, locate, parse

MAX_FILE_BYTES = 10_000_000  # the shipped missions are 1-6 kB


def load_mission(path: str | Path) -> Mission:
    """The mission in the YAML file at `path`, validated; MissionError naming file, line and field otherwise."""
    file = str(path)
    if not file.strip():  # Path("") is the current folder: "is a directory" would puzzle
        raise MissionError("expected the path of a mission file, found an empty one", file=repr(file))
    try:
        data = _read_bytes(path, file)
        if len(data) > MAX_FILE_BYTES:
            raise MissionError(f"larger than {MAX_FILE_BYTES // 1_000_000} MB: not a mission file", file=file)
        text = data.decode("utf-8")
    except FileNotFoundError:
        raise MissionError("no such file", file=file) from None
    except IsADirectoryError:
        raise MissionError("is a directory, not a mission file", file=file) from None
    except UnicodeDecodeError as exc:
        raise MissionError(f"not UTF-8 text ({exc.reason} at byte {exc.start})", file=file) from None
    except OSError as exc:
        raise MissionError(f"cannot read: {exc.strerror}", file=file) from None
    return load_mission_text(text, source=file)


def _read_bytes(path: str | Path, file: str) -> bytes:
    """At most MAX_FILE_BYTES + 1 bytes of a regular file. Opened non-blocking (opening a pipe for reading waits
    for a writer) and checked by fstat of what was opened, not of the path."""
    fd = os.open(path, os.O_RDONLY | os.O_NONBLOCK)
    try:
        mode = os.fstat(fd).st_mode
        if stat.S_ISDIR(mode):
            raise IsADirectoryError(path)
        if not stat.S_ISREG(mode):  # /dev/zero was read until memory ran out
            raise MissionError("not a regular file (a device, a pipe?): give a mission file", file=file)
        chunks, size = [], 0
        while size <= MAX_FILE_BYTES and (chunk := os.read(fd, MAX_FILE_BYTES + 1 - size)):
            chunks.append(chunk)
            size += len(chunk)
        return b"".join(chunks)
    finally:
        os.close(fd)


def load_mission_text(text: str, source: str = "<text>") -> Mission:
    """The mission in YAML `text`; `source` names it in errors and becomes Mission.source."""
    try:
        data, marks = parse(text)
    except YamlProblem as exc:
        raise MissionError(exc.message, file=source, where=exc.where, line=exc.line, column=exc.column) from None
    if not isinstance(data, dict):
        found = "an empty file" if data is None else {list: "a list", str: "a text", int: "a number", float: "a number",
                                                       bool: "true or false"}.get(type(data), "a single value")
        raise MissionError(f"expected a mapping of mission sections (name, arena, robots, phases, ...), found {found}",
                           file=source, line=1 if data is not None else None, column=1 if data is not None else None)
    try:
        mission = checked(build(Mission, data))
    except SchemaError as exc:
        line_col = locate(marks, exc.path)
        raise MissionError(exc.message, file=source, where=format_path(exc.path) or None,
                           line=line_col[0] if line_col else None, column=line_col[1] if line_col else None) from None
    return dataclasses.replace(mission, source=source)
