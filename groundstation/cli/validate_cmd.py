"""`gs validate MISSION...`: check mission files before anything starts.

Exit 0 with a one-paragraph summary per file when all are valid; exit 2 with
one message per bad file (file:line:column: field.path: expected ..., found ...),
never a traceback. Several files can be checked in one run (one interpreter start).
"""

from __future__ import annotations

import typer
from rich.console import Console
from rich.markup import escape

from groundstation.errors import InputError
from groundstation.mission import load_mission
from groundstation.mission.summary import describe

_out = Console(highlight=False, soft_wrap=True)
_err = Console(stderr=True, highlight=False, soft_wrap=True)


def validate(missions: list[str] = typer.Argument(..., metavar="MISSION...", help="mission YAML file(s)")) -> None:
    """Validate mission files: exit 0 and a summary when valid, exit 2 naming the file and field when not."""
    failed = 0
    for path in missions:
        try:
            mission = load_mission(path)
        except InputError as exc:
            _err.print(f"[bold red]error:[/] {escape(str(exc))}")
            failed += 1
            continue
        _out.print(escape(describe(mission)))
    if failed:
        raise typer.Exit(2)
