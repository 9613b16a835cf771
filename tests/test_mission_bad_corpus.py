"""Every file in tests/data/bad_missions/ is refused with exit code 2 and a message naming the field.

Each file says in its header what is wrong: `# field: <path>` (the field path the message must name)
and/or `# message: <text>` (a piece of the message). The real `gs validate` runs once in a
subprocess over the whole corpus (an interpreter start costs ~1.5 s with torch); each file is also
run through the same typer command in-process, for its own exit code.
"""

from __future__ import annotations

import re
import subprocess
import sys
from pathlib import Path

import pytest
from typer.testing import CliRunner

from groundstation.cli.main import app
from groundstation.mission import MissionError, load_mission

ROOT = Path(__file__).resolve().parents[1]
CORPUS = sorted((ROOT / "tests/data/bad_missions").glob("*.yaml"))
GS = Path(sys.executable).parent / "gs"


def _expectation(path: Path) -> tuple[str | None, str | None]:
    text = path.read_text()
    field = re.search(r"^# field: (.+)$", text, re.M)
    message = re.search(r"^# message: (.+)$", text, re.M)
    assert field or message, f"{path.name} says neither which field nor which message to expect"
    return (field[1] if field else None), (message[1] if message else None)


def _check_message(path: Path, text: str) -> None:
    field, message = _expectation(path)
    assert str(path.name) in text
    if field:
        assert f": {field}: " in text, f"{path.name}: no field path {field!r} in {text!r}"
    if message:
        assert message in text, f"{path.name}: {message!r} not in {text!r}"


def test_the_corpus_is_large_enough():
    assert len(CORPUS) >= 20


@pytest.mark.parametrize("path", CORPUS, ids=lambda p: p.stem)
def test_loader_raises_a_mission_error_naming_the_field(path: Path):
    field, _ = _expectation(path)
    with pytest.raises(MissionError) as info:
        load_mission(path)
    assert info.value.file == str(path)
    assert info.value.where == field
    _check_message(path, str(info.value))


@pytest.mark.parametrize("path", CORPUS, ids=lambda p: p.stem)
def test_validate_command_exits_2_without_a_traceback(path: Path):
    result = CliRunner().invoke(app, ["validate", str(path)])
    assert result.exit_code == 2, result.output
    assert "Traceback" not in result.output
    _check_message(path, " ".join(result.output.split()))


def test_gs_validate_subprocess_refuses_every_bad_file():
    result = subprocess.run([str(GS), "validate", *map(str, CORPUS)], capture_output=True, text=True, timeout=300)
    assert result.returncode == 2
    assert "Traceback" not in result.stdout + result.stderr
    assert result.stdout == ""
    errors = [line for line in result.stderr.splitlines() if line.startswith("error: ")]
    assert len(errors) == len(CORPUS)
    for path, line in zip(CORPUS, errors):
        _check_message(path, line)


def test_gs_validate_subprocess_on_one_bad_file_exits_2():
    path = ROOT / "tests/data/bad_missions/yaml_syntax_error.yaml"
    result = subprocess.run([str(GS), "validate", str(path)], capture_output=True, text=True, timeout=120)
    assert (result.returncode, result.stdout) == (2, "")
    assert re.fullmatch(r"error: \S+yaml_syntax_error\.yaml:5:1: YAML syntax error: .+\n", result.stderr)


def test_a_missing_file_is_a_message_too():
    result = CliRunner().invoke(app, ["validate", "no/such/mission.yaml"])
    assert result.exit_code == 2 and "no/such/mission.yaml: no such file" in result.output


def test_a_folder_or_an_empty_path_is_named_for_what_it_is(tmp_path):
    folder = CliRunner().invoke(app, ["validate", str(tmp_path)])
    assert folder.exit_code == 2 and f"{tmp_path}: is a directory, not a mission file" in folder.output
    empty = CliRunner().invoke(app, ["validate", ""])
    assert empty.exit_code == 2 and "'': expected the path of a mission file, found an empty one" in empty.output


def test_a_device_a_pipe_or_a_huge_file_is_refused_without_reading_it_all(tmp_path):
    """/dev/zero was read until the machine ran out of memory; opening a pipe blocks until a writer comes."""
    import os

    fifo = tmp_path / "pipe.yaml"
    os.mkfifo(fifo)
    huge = tmp_path / "huge.yaml"
    huge.write_bytes(b"#" * (10_000_000 + 1))
    for path, says in (("/dev/zero", "not a regular file"), (str(fifo), "not a regular file"),
                       (str(huge), "larger than 10 MB")):
        result = CliRunner().invoke(app, ["validate", path])
        assert result.exit_code == 2 and f"{path}: {says}" in result.output
