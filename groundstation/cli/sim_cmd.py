"""`gs sim MISSION`: the simulated room (virtual Crazyflies, obstacles, motion capture) and the lockstep clock."""

from __future__ import annotations

from typing import Annotated, Optional

import typer

from groundstation.limits import SEED_MAX
from groundstation.processes.common import (BusOptions, ConnectOpt, ListenOpt, LockstepOpt, LogLevelOpt,
                                            ZenohConfigOpt)


def sim(
    mission: Annotated[str, typer.Argument(metavar="MISSION", help="mission YAML file")],
    lockstep: LockstepOpt = None,
    seed: Annotated[int, typer.Option(min=0, max=SEED_MAX, help="seed of the motion-capture noise and dropouts")] = 0,
    wait_for: Annotated[str, typer.Option(
        "--wait-for", metavar="NAMES", help="comma-separated processes (gs/alive/<name>) to wait for before the "
        "first tick")] = "radio,tracker,sequencer",
    start_timeout: Annotated[float, typer.Option(
        "--start-timeout", min=0.0, help="seconds to wait for them before starting anyway")] = 30.0,
    tick_timeout: Annotated[Optional[float], typer.Option(
        "--tick-timeout", min=0.001, help="lockstep: seconds to wait for a tick's answers (default: "
        "clock.tick_timeout_s)")] = None,
    max_ticks: Annotated[Optional[int], typer.Option("--max-ticks", min=1, help="stop after this many ticks")] = None,
    connect: ConnectOpt = None,
    listen: ListenOpt = None,
    zenoh_config: ZenohConfigOpt = None,
    log_level: LogLevelOpt = "info",
) -> None:
    """Simulate the mission's drones, obstacles and motion capture; in lockstep, drive the clock."""
    from groundstation.processes.sim import SimOptions, run

    names = tuple(name.strip() for name in wait_for.split(",") if name.strip())
    raise typer.Exit(run(SimOptions(mission, BusOptions.from_cli(connect, listen, zenoh_config), lockstep, seed, names,
                                    start_timeout, tick_timeout, max_ticks, log_level)))
