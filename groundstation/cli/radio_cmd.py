"""`gs radio MISSION`: the radio manager (setpoints and commands -> CRTP -> mock radio or cflib)."""

from __future__ import annotations

from typing import Annotated

import typer

from groundstation.limits import SEED_MAX
from groundstation.processes.common import (BusOptions, ConnectOpt, ListenOpt, LockstepOpt, LogLevelOpt,
                                            ZenohConfigOpt)


def radio(
    mission: Annotated[str, typer.Argument(metavar="MISSION", help="mission YAML file")],
    lockstep: LockstepOpt = None,
    seed: Annotated[int, typer.Option(min=0, max=SEED_MAX, help="seed of the mock radio's loss and latency draws")] = 0,
    pose_hz: Annotated[float, typer.Option("--pose-hz", help="external-pose broadcast rate, Hz of mocap time "
                                           "(0: none)")] = 25.0,
    stats_period: Annotated[float, typer.Option("--stats-period", help="radio/stats period, s")] = 0.5,
    require_takeoff: Annotated[bool, typer.Option(
        "--require-takeoff/--no-require-takeoff", help="hold setpoints back until a radio/cmd takeoff")] = True,
    broadcast_repeats: Annotated[int, typer.Option("--broadcast-repeats", help="sends per broadcast command")] = 3,
    fallback_lead: Annotated[tuple[float, float] | None, typer.Option(
        "--fallback-lead", metavar="VEL_S ACC_S2",
        help="where a setpoint is beyond the full-state packet's int16 range (|p| > 32.767 m), the position-only "
             "setpoint sent instead leads by VEL_S x velocity + ACC_S2 x acceleration; default: the virtual "
             "firmware's kd/kp and 1/kp (0.75 1/6), exact for it; 1/Kp 0 for a Crazyflie's PID controller "
             "(Kp: posCtlPid.xKp)")] = None,
    connect: ConnectOpt = None,
    listen: ListenOpt = None,
    zenoh_config: ZenohConfigOpt = None,
    log_level: LogLevelOpt = "info",
) -> None:
    """Forward setpoints, high-level commands and motion-capture poses to the drones; publish radio statistics."""
    from groundstation.processes.radio import RadioOptions, run
    from groundstation.radio import PositionFold

    raise typer.Exit(run(RadioOptions(mission, BusOptions.from_cli(connect, listen, zenoh_config), lockstep, seed,
                                      pose_hz, stats_period, require_takeoff, broadcast_repeats,
                                      PositionFold(*fallback_lead) if fallback_lead else PositionFold(), log_level)))
