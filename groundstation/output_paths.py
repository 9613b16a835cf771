"""Where a person asks for output (--out, --summary, --record, --log-dir): checked writable before any work starts.

A bench that runs for an hour, or a mission that flies for minutes, would otherwise find out only when it writes
its results, with a traceback and nothing saved. Each check tries for real (permissions say little to root, or
on a read-only or virtual file system): it makes the folders that are missing, writes, and removes again what
it made, so that a refused command line leaves nothing behind; an existing file is opened for appending only,
so it is not truncated.
"""

from __future__ import annotations

import contextlib
import tempfile
from collections.abc import Iterator
from pathlib import Path
from typing import TypeVar

import typer

from groundstation.errors import InputError

PathValue = TypeVar("PathValue", str, Path, None)


@contextlib.contextmanager
def _folders_made_for_the_check(folder: Path) -> Iterator[None]:
    missing = []
    probe = folder
    while not probe.exists() and probe != probe.parent:
        missing.append(probe)
        probe = probe.parent
    made = []
    try:
        for path in reversed(missing):
            path.mkdir()
            made.append(path)
        yield
    finally:
        for path in reversed(made):
            with contextlib.suppress(OSError):
                path.rmdir()


def writable_file(path: str | Path, where: str) -> Path:
    """A file path that can be written; InputError naming `where` otherwise."""
    target = Path(path)
    try:
        with _folders_made_for_the_check(target.parent):
            existed = target.exists()
            with open(target, "ab"):
                pass
            if not existed:
                target.unlink()
    except OSError as exc:
        raise InputError(f"cannot write {target}: {exc.strerror or exc}", where=where) from None
    return target


def writable_dir(path: str | Path, where: str) -> Path:
    """A folder that files can be written into (it may not exist yet); InputError naming `where` otherwise."""
    folder = Path(path)
    try:
        with _folders_made_for_the_check(folder), tempfile.TemporaryFile(dir=folder):
            pass
    except OSError as exc:
        raise InputError(f"cannot write into {folder}: {exc.strerror or exc}", where=where) from None
    return folder


def _flag(param: typer.CallbackParam) -> str:
    return max(param.opts, key=len) if param.opts else str(param.name)


def writable_dir_option(value: PathValue, param: typer.CallbackParam) -> PathValue:
    """Typer callback of a folder option (a bench's --out, --log-dir): checked when the command line is read; the
    value goes on as it came (a str option stays a str)."""
    if value is not None:
        writable_dir(value, _flag(param))
    return value


def writable_file_option(value: PathValue, param: typer.CallbackParam) -> PathValue:
    """Typer callback of a file option (--summary, --record, a PNG's --out), as writable_dir_option."""
    if value is not None:
        writable_file(value, _flag(param))
    return value
