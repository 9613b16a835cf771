"""`gs worker`: a planner worker process (docs/cli.md). Planner settings come from the mission."""

from __future__ import annotations

from typing import Annotated, Optional

import typer

from groundstation.limits import MAX_HORIZON, MAX_SAMPLES, MAX_WORKERS
from groundstation.processes.common import (BusOptions, ConnectOpt, ListenOpt, LockstepOpt, LogLevelOpt,
                                            ZenohConfigOpt, check_log_level)


def worker(
    drone: Annotated[Optional[list[str]], typer.Option(
        "--drone", metavar="NAME", help="a drone to plan from the start (repeatable); none: wait for dispatch")] = None,
    workers_per_process: Annotated[Optional[int], typer.Option(
        "--workers-per-process", min=1, max=MAX_WORKERS,
        help="how many drones this process plans at most, batched in one planner "
             "call (default: the number of --drone, at least 1)")] = None,
    mission: Annotated[Optional[str], typer.Option(
        "--mission", metavar="FILE", help="mission file (default: fetched from the running sequencer)")] = None,
    worker_id: Annotated[Optional[str], typer.Option(
        "--worker-id", help="its name on the bus, gs/workers/<id> (default w-<first drone> or w-<host>-<pid>)")] = None,
    device: Annotated[str, typer.Option("--device", help="torch device of the planner: cpu, cuda, cuda:1")] = "cpu",
    samples: Annotated[Optional[int], typer.Option(
        "--samples", min=1, max=MAX_SAMPLES, help="override planner.samples (K)")] = None,
    horizon: Annotated[Optional[int], typer.Option(
        "--horizon", min=1, max=MAX_HORIZON, help="override planner.horizon (H)")] = None,
    phase: Annotated[float, typer.Option(
        "--phase", min=0.0, max=1.0, help="realtime: start each cycle at this fraction of the planning period "
                                          "(workers sharing cores plan in turn; gs launch spreads its workers)")] = 0.0,
    connect: ConnectOpt = None,
    listen: ListenOpt = None,
    zenoh_config: ZenohConfigOpt = None,
    lockstep: LockstepOpt = None,
    log_level: LogLevelOpt = "info",
) -> None:
    """Plan drones with GRF-MPPI and stream their setpoints (docs/runtime.md, "Planner workers")."""
    from groundstation.cli.device_option import check_device
    from groundstation.processes import worker as process
    from groundstation.processes.hub_file import default_connect

    check_log_level(log_level)
    drones = tuple(drone or ())
    options = process.WorkerOptions(
        mission=mission, drones=drones, capacity=workers_per_process or max(1, len(drones)), worker_id=worker_id,
        device=check_device(device), bus=BusOptions.from_cli(connect or default_connect(), listen, zenoh_config),
        lockstep=lockstep, samples=samples, horizon=horizon, phase=phase % 1.0, log_level=log_level)
    raise typer.Exit(process.run(options))
