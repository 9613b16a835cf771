"""`gs bench wallclock`: whole wall-clock launches of a mission with the host's steal beside each, on `gs bench`."""

from __future__ import annotations

from pathlib import Path
from typing import Annotated

import typer

from groundstation.cli.bench_options import DeviceOpt, OutOpt, console, positive, progress_bar
from groundstation.experiments import wallclock
from groundstation.experiments.results import invoked_command, number
from groundstation.mission import load_mission


def wallclock_bench(
    mission: Annotated[Path, typer.Option(help="The mission to fly in wall-clock time.")] = wallclock.DEFAULT_MISSION,
    runs: Annotated[int, typer.Option(help="Whole launches, one after another.")] = 5,
    workers_per_process: Annotated[int, typer.Option(help="Drones each worker process plans (gs launch's flag).")] = 5,
    samples: Annotated[int, typer.Option(
        help="K per drone and cycle (gs launch --samples); 0: the mission's own.")] = 256,
    device: DeviceOpt = "cpu",
    latency_target_ms: Annotated[float, typer.Option(help="p95 latency a run must meet, ms.")] = 50.0,
    timeout: Annotated[float, typer.Option(help="Wall-clock limit of each run, s (gs launch --timeout).")] = 300.0,
    out: OutOpt = Path("results/wallclock"),
) -> None:
    """The runtime's wall-clock target: planners at the mission's rate, p95 mocap-to-drone latency (docs/runtime.md)."""
    protocol = wallclock.check_protocol(wallclock.WallclockProtocol(
        mission=mission, runs=positive(runs, "--runs"),
        workers_per_process=positive(workers_per_process, "--workers-per-process"),
        samples=None if samples == 0 else positive(samples, "--samples"),
        device=device, latency_target_ms=latency_target_ms, timeout_s=timeout))
    loaded = load_mission(protocol.mission)  # a bad mission file: exit 2 before any run

    def report(row: dict) -> None:
        console.print(f"run {row['run']}: {'met' if row['met'] else 'missed'}, planner Hz min "
                      f"{number(row.get('planner_hz_min'))}, latency p50 / p95 "
                      f"{number(row.get('latency_ms_p50'), 1)} / {number(row.get('latency_ms_p95'), 1)} ms, "
                      f"steal {wallclock.steal_text(row['steal'])}"
                      + (f" ({row['failure']})" if row["failure"] else ""))
        progress.advance(task)

    with progress_bar() as progress:
        task = progress.add_task("wallclock", total=protocol.runs)
        payload = wallclock.bench(protocol, loaded, out, command=invoked_command(), on_run=report)
    s = payload["summary"]
    console.print(f"met in {s['met']} of {s['runs']} runs; wrote {out / 'wallclock.json'} and {out / 'wallclock.md'}")
