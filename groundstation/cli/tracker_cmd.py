"""`gs tracker MISSION`: motion capture -> drone state estimates and obstacle tracks."""

from __future__ import annotations

from typing import Annotated, Optional

import typer

from groundstation.processes.common import (BusOptions, ConnectOpt, ListenOpt, LockstepOpt, LogLevelOpt,
                                            ZenohConfigOpt)


def tracker(
    mission: Annotated[str, typer.Argument(metavar="MISSION", help="mission YAML file")],
    lockstep: LockstepOpt = None,
    state_hz: Annotated[Optional[float], typer.Option(
        "--state-hz", help="publish states and tracks at this rate of mocap time (default: 4 x the planner rate in "
        "realtime, at most every frame; once per tick in lockstep; 0: ticks only)")] = None,
    connect: ConnectOpt = None,
    listen: ListenOpt = None,
    zenoh_config: ZenohConfigOpt = None,
    log_level: LogLevelOpt = "info",
) -> None:
    """Estimate every drone's state and track obstacles from motion capture."""
    from groundstation.processes.tracker import TrackerOptions, run

    raise typer.Exit(run(TrackerOptions(mission, BusOptions.from_cli(connect, listen, zenoh_config), lockstep,
                                        state_hz, log_level)))
