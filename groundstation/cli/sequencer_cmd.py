"""`gs sequencer MISSION`: the mission sequencer process (docs/cli.md)."""

from __future__ import annotations

from typing import Annotated, Optional

import typer

from groundstation.output_paths import writable_file_option
from groundstation.processes.common import (BusOptions, ConnectOpt, ListenOpt, LockstepOpt, LogLevelOpt,
                                            ZenohConfigOpt, check_log_level)


def sequencer(
    mission: Annotated[str, typer.Argument(metavar="MISSION", help="mission YAML file")],
    summary: Annotated[Optional[str], typer.Option(
        "--summary", metavar="PATH", help="write the summary here", callback=writable_file_option)] = None,
    worker_wait_s: Annotated[float, typer.Option(
        "--worker-wait-s", min=0, help="wall time to wait for a worker per drone, then fly those with one")] = 60.0,
    connect: ConnectOpt = None,
    listen: ListenOpt = None,
    zenoh_config: ZenohConfigOpt = None,
    lockstep: LockstepOpt = None,
    log_level: LogLevelOpt = "info",
) -> None:
    """Run a mission over the bus: dispatch, takeoff, phases, events, landing, summary. Exit 0 when it completed."""
    from groundstation.processes import sequencer as process
    from groundstation.processes.hub_file import default_connect

    check_log_level(log_level)
    options = process.SequencerOptions(
        mission=mission, bus=BusOptions.from_cli(connect or default_connect(), listen, zenoh_config),
        summary=summary, lockstep=lockstep, worker_wait_s=worker_wait_s, log_level=log_level)
    raise typer.Exit(process.run(options))
