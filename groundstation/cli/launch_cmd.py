"""`gs launch MISSION`: start and supervise every process of a mission on this machine (docs/cli.md)."""

from __future__ import annotations

from typing import Annotated, Optional

import typer

from groundstation.limits import MAX_HORIZON, MAX_SAMPLES, MAX_WORKERS
from groundstation.output_paths import writable_dir_option, writable_file_option
from groundstation.processes.common import LockstepOpt, LogLevelOpt, check_log_level


def launch(
    mission: Annotated[str, typer.Argument(metavar="MISSION", help="mission YAML file (validated first: exit 2)")],
    summary: Annotated[Optional[str], typer.Option(
        "--summary", metavar="PATH", help="write the summary here", callback=writable_file_option)] = None,
    headless: Annotated[bool, typer.Option(
        "--headless", help="no dashboard (with --record: one that only records)")] = False,
    record: Annotated[Optional[str], typer.Option(
        "--record", metavar="PATH", help="the dashboard records the whole mission to this .rrd (also with "
                                         "--headless)", callback=writable_file_option)] = None,
    lockstep: LockstepOpt = None,
    device: Annotated[str, typer.Option("--device", help="torch device of the planners: cpu, cuda, cuda:1")] = "cpu",
    workers_per_process: Annotated[int, typer.Option(
        "--workers-per-process", min=1, max=MAX_WORKERS,
        help="drones each worker process plans, batched in one planner call")] = 1,
    workers: Annotated[Optional[int], typer.Option(
        "--workers", min=0, max=MAX_WORKERS,
        help="worker processes to start (default: enough for every drone); drones beyond them "
             "wait for workers started elsewhere with `gs worker --connect`")] = None,
    spare_workers: Annotated[int, typer.Option(
        "--spare-workers", min=0, max=MAX_WORKERS,
        help="extra worker processes that plan nothing until the redispatch policy (or a "
             "gs kill) hands them a drone")] = 0,
    samples: Annotated[Optional[int], typer.Option(
        "--samples", min=1, max=MAX_SAMPLES, help="override the planner's K")] = None,
    horizon: Annotated[Optional[int], typer.Option(
        "--horizon", min=1, max=MAX_HORIZON, help="override the planner's H")] = None,
    listen: Annotated[Optional[str], typer.Option(
        "--listen", metavar="ENDPOINT", help="the hub's endpoint (default tcp/127.0.0.1:<a free port>)")] = None,
    log_dir: Annotated[Optional[str], typer.Option(
        "--log-dir", metavar="DIR",
        help="where each process writes its log (default results/logs/<mission>-<time>-<pid>)",
        callback=writable_dir_option)] = None,
    worker_wait_s: Annotated[float, typer.Option(
        "--worker-wait-s", min=0, help="how long the sequencer waits for a worker for every drone")] = 60.0,
    timeout: Annotated[Optional[float], typer.Option(
        "--timeout", min=1, help="wall-clock limit: then every drone lands and the launch exits 1")] = None,
    spawn: Annotated[Optional[str], typer.Option(
        "--spawn", metavar="fork|exec", help="fork: the children are forked from the launcher once it has imported "
                                            "their code (seconds to start; the default on Linux with --device cpu); "
                                            "exec: each child a new interpreter")] = None,
    wait_for: Annotated[str, typer.Option(
        "--wait-for", metavar="NAMES", help="comma-separated processes joining from outside (their tokens "
                                            "gs/alive/<name>: a recorder, a test's observer) that the sim's first "
                                            "tick waits for, at most 30 s")] = "",
    log_level: LogLevelOpt = "info",
) -> None:
    """Run a mission: sim, radio, tracker, planner workers, sequencer (and the dashboard unless --headless
    without --record).

    Exit 0 when the mission completed, 1 when it did not or a process died unexpectedly, 2 when the
    mission (or an option) is invalid, 130 after Ctrl-C (every drone lands first).
    """
    from groundstation.processes import launch as process
    from groundstation.cli.device_option import check_device

    check_log_level(log_level)
    options = process.LaunchOptions(
        mission=mission, summary=summary, headless=headless, record=record, lockstep=lockstep,
        device=check_device(device), workers_per_process=workers_per_process, workers=workers,
        spare_workers=spare_workers, samples=samples, horizon=horizon,
        listen=None if listen is None else process.check_hub_endpoint(listen),
        log_dir=log_dir,
        worker_wait_s=worker_wait_s, timeout_s=timeout, log_level=log_level,
        wait_for=process.check_wait_for(wait_for), spawn=spawn)
    raise typer.Exit(process.run(options))
