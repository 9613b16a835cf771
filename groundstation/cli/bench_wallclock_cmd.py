"""`gs bench wallclock`: whole wall-clock launches of a mission with the host's steal beside each, on `gs bench`."""

from __future__ import annotations

from pathlib import Path

import typer

from groundstation.cli.bench_cmd import _device, _out, _positive, _progress
from groundstation.experiments import wallclock
from groundstation.experiments.results import invoked_command, number
from groundstation.mission import load_mission
from groundstation.output_paths import writable_dir_option


def wallclock_bench(
    mission: Path = typer.Option(wallclock.DEFAULT_MISSION, help="The mission to fly in wall-clock time."),
    runs: int = typer.Option(5, help="Whole launches, one after another."),
    workers_per_process: int = typer.Option(5, help="Drones each worker process plans (gs launch's flag)."),
    samples: int = typer.Option(256, help="K per drone and cycle (gs launch --samples); 0: the mission's own."),
    device: str = typer.Option("cpu", help="Torch device of the planners (cpu, cuda)."),
    latency_target_ms: float = typer.Option(50.0, help="p95 latency a run must meet, ms."),
    timeout: float = typer.Option(300.0, help="Wall-clock limit of each run, s (gs launch --timeout)."),
    out: Path = typer.Option(Path("results/wallclock"), help="Directory for wallclock.json, wallclock.md, runs/.",
                             callback=writable_dir_option),
) -> None:
    """The runtime's wall-clock target: planners at the mission's rate, p95 mocap-to-drone latency (docs/runtime.md)."""
    protocol = wallclock.check_protocol(wallclock.WallclockProtocol(
        mission=mission, runs=_positive(runs, "--runs"),
        workers_per_process=_positive(workers_per_process, "--workers-per-process"),
        samples=None if samples == 0 else _positive(samples, "--samples"),
        device=_device(device), latency_target_ms=latency_target_ms, timeout_s=timeout))
    loaded = load_mission(protocol.mission)  # a bad mission file: exit 2 before any run

    def report(row: dict) -> None:
        _out.print(f"run {row['run']}: {'met' if row['met'] else 'missed'}, planner Hz min "
                   f"{number(row.get('planner_hz_min'))}, latency p50 / p95 {number(row.get('latency_ms_p50'), 1)} / "
                   f"{number(row.get('latency_ms_p95'), 1)} ms, steal {wallclock.steal_text(row['steal'])}"
                   + (f" ({row['failure']})" if row["failure"] else ""))
        progress.advance(task)

    with _progress() as progress:
        task = progress.add_task("wallclock", total=protocol.runs)
        payload = wallclock.bench(protocol, loaded, out, command=invoked_command(), on_run=report)
    s = payload["summary"]
    _out.print(f"met in {s['met']} of {s['runs']} runs; wrote {out / 'wallclock.json'} and {out / 'wallclock.md'}")
