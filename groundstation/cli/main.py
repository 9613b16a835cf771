"""The `gs` command (also installed as `groundstation`).

Each concern registers its subcommands from its own module, so that adding a
command is adding a file and one line here.
"""

from __future__ import annotations

import importlib
import sys

import typer
from rich.console import Console
from rich.markup import escape
from typer.core import TyperCommand, TyperGroup

from groundstation.errors import InputError

# subcommand groups whose modules import torch and the experiments (about 2 s): loaded when named, so that the
# operator's commands (gs kill, gs status, gs land, gs emergency) answer at once
_LAZY_GROUPS = {"patterns": "groundstation.cli.patterns_cmd", "bench": "groundstation.cli.bench_cmd"}


class _LazyGroups(TyperGroup):
    """The root `gs` group: the groups in _LAZY_GROUPS are imported on first use (or for `gs --help`)."""

    def list_commands(self, ctx: typer.Context) -> list[str]:
        return [*super().list_commands(ctx), *(name for name in _LAZY_GROUPS if name not in self.commands)]

    def get_command(self, ctx: typer.Context, cmd_name: str) -> TyperCommand | TyperGroup | None:
        if cmd_name in _LAZY_GROUPS and cmd_name not in self.commands:
            group = typer.main.get_command(importlib.import_module(_LAZY_GROUPS[cmd_name]).app)
            group.name = cmd_name
            self.add_command(group)
        return super().get_command(ctx, cmd_name)


app = typer.Typer(
    name="gs",
    cls=_LazyGroups,
    help="Ground station for pattern-forming drone swarms (GRF-MPPI planner, zenoh bus, sim or real Crazyflies).",
    no_args_is_help=True,
    pretty_exceptions_enable=False,
    add_completion=False,
)

from groundstation.cli import dashboard_cmd  # noqa: E402
from groundstation.cli import validate_cmd  # noqa: E402
from groundstation.cli import sim_cmd  # noqa: E402
from groundstation.cli import radio_cmd  # noqa: E402
from groundstation.cli import tracker_cmd  # noqa: E402
from groundstation.cli import launch_cmd  # noqa: E402
from groundstation.cli import worker_cmd  # noqa: E402
from groundstation.cli import sequencer_cmd  # noqa: E402
from groundstation.cli import operator_cmd  # noqa: E402

app.add_typer(dashboard_cmd.app, name="dashboard")
app.command("validate")(validate_cmd.validate)
app.command("sim")(sim_cmd.sim)
app.command("radio")(radio_cmd.radio)
app.command("tracker")(tracker_cmd.tracker)
app.command("launch")(launch_cmd.launch)
app.command("worker")(worker_cmd.worker)
app.command("sequencer")(sequencer_cmd.sequencer)
app.command("status")(operator_cmd.status)
app.command("kill")(operator_cmd.kill)
app.command("land")(operator_cmd.land)
app.command("emergency")(operator_cmd.emergency)
app.command("advance")(operator_cmd.advance)


def _print_version(wanted: bool) -> None:
    if wanted:
        from importlib.metadata import PackageNotFoundError, version

        try:
            print(f"gs (swarm-groundstation) {version('swarm-groundstation')}")
        except PackageNotFoundError:  # run from a source tree that was never installed
            print("gs (swarm-groundstation, not installed)")
        raise typer.Exit()


@app.callback()
def _root(version: bool = typer.Option(False, "--version", is_eager=True, callback=_print_version,
                                       help="print the version and exit")) -> None:
    pass  # the root group's options only (its help is the app's)


def main(args: list[str] | None = None) -> None:
    """Entry point (args: the command line after `gs`, default sys.argv[1:]): bad input is a message and exit
    code 2, never a traceback."""
    try:
        app(args=args)
    except InputError as exc:
        # a console made now: one made at import would keep the colours of the terminal of whoever imported it
        # (a forked `gs launch` child writes to its log file)
        Console(stderr=True).print(f"[bold red]error:[/] {escape(str(exc))}", highlight=False)
        sys.exit(2)


if __name__ == "__main__":
    main()
