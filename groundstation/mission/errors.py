"""MissionError: an InputError that names the mission file, the line and the field path."""

from __future__ import annotations

from groundstation.errors import InputError


class MissionError(InputError):
    """A mission file that cannot run: "aero.yaml:42:7: phases[2].pattern.size: expected ..., found ...".

    `file` is the file as given, `where` the field path (None for a file-level
    problem such as a YAML syntax error), `line` and `column` (1-based) where the
    field is written when known, `detail` the message without the location.
    """

    def __init__(self, detail: str, *, file: str, where: str | None = None, line: int | None = None,
                 column: int | None = None) -> None:
        super().__init__(detail, where=where or None)
        self.file, self.line, self.column, self.detail = file, line, column, detail
        location = file if line is None else f"{file}:{line}:{column}"
        self.args = (f"{location}: {self.args[0]}",)
