"""`gs bench wallclock`: the runtime's wall-clock target as a benchmark.

Each run is a whole `gs launch MISSION --realtime --headless` in a process of its own, read back from its
summary JSON: every drone's planner rate and the radio manager's latency from a motion-capture frame to the
setpoint reaching the drone (docs/runtime.md). Beside each run stands the share of this machine's CPU time the
hypervisor took while it ran ("steal", from /proc/stat on Linux): on a virtual machine the latency follows that
share (docs/results.md, "Wall-clock mode"), so a figure without it cannot be compared with another.
"""

from __future__ import annotations

import json
import statistics
import subprocess
import sys
import time
from collections.abc import Callable, Sequence
from dataclasses import asdict, dataclass
from pathlib import Path
from typing import Any

import torch

from groundstation.bus.payloads import LATENCY_STAGES
from groundstation.errors import InputError
from groundstation.experiments.planner_speed import SpeedSetting, timed_cycles
from groundstation.experiments.results import markdown_table, number, write_results
from groundstation.mission import Mission

DEFAULT_MISSION = Path("mission_files/aero.yaml")
PROC_STAT = Path("/proc/stat")
# the rate is measured over windows of 20 cycles on the grid they are due on: 10.00 Hz reads 9.99-10.01
RATE_TOLERANCE = 0.005
# one worker's cycle in the default runs (5 drones, K 256, H 15, whatever the flags), timed before and after each run
# on one thread as the workers plan: how fast this machine computes just then, which the steal alone does not tell
PROBE = SpeedSetting("probe", agents=5, samples=256, horizon=15, dt=0.1)
PROBE_CYCLES = 20


@dataclass(frozen=True)
class WallclockProtocol:
    """runs: whole launches one after another; samples None: the mission's K; timeout_s: per run."""

    mission: Path = DEFAULT_MISSION
    runs: int = 5
    workers_per_process: int = 5
    samples: int | None = 256
    device: str = "cpu"
    latency_target_ms: float = 50.0
    timeout_s: float = 300.0


@dataclass(frozen=True)
class CpuTimes:
    """The machine's CPU time in clock ticks from /proc/stat's `cpu` line: all of it, and the hypervisor's."""

    total: int
    steal: int


def read_cpu_times(path: Path = PROC_STAT) -> CpuTimes | None:
    """Now's CPU times; None where the file is missing or not Linux's (macOS, a container without /proc)."""
    try:
        first = path.read_text().splitlines()[0].split()
    except (OSError, IndexError):
        return None
    if len(first) < 9 or first[0] != "cpu":
        return None
    try:
        ticks = [int(v) for v in first[1:9]]  # user nice system idle iowait irq softirq steal (guest is in user)
    except ValueError:
        return None
    return CpuTimes(total=sum(ticks), steal=ticks[7])


def steal_share(before: CpuTimes | None, after: CpuTimes | None) -> float | None:
    """The fraction of the CPU time between two readings that the hypervisor took (None without both)."""
    if before is None or after is None or after.total <= before.total:
        return None
    return (after.steal - before.steal) / (after.total - before.total)


def cycle_probe_ms(cycles: int = PROBE_CYCLES) -> float:
    """The median ms of `cycles` planning cycles of PROBE on one torch thread (the caller's count put back)."""
    threads = torch.get_num_threads()
    torch.set_num_threads(1)
    try:
        return statistics.median(timed_cycles(PROBE, cycles)[0])
    finally:
        torch.set_num_threads(threads)


def launch_argv(protocol: WallclockProtocol, summary: Path, log_dir: Path) -> list[str]:
    """The `gs launch` command line of one run."""
    argv = [sys.executable, "-m", "groundstation.cli.main", "launch", str(protocol.mission), "--realtime",
            "--headless", "--workers-per-process", str(protocol.workers_per_process), "--device", protocol.device,
            "--summary", str(summary), "--log-dir", str(log_dir), "--timeout", str(protocol.timeout_s)]
    if protocol.samples is not None:
        argv += ["--samples", str(protocol.samples)]
    return argv


def run_row(run: int, summary: dict[str, Any] | None, steal: float | None, planner_hz: float,
            latency_target_ms: float, failure: str | None = None,
            probe_ms: tuple[float, float] | None = None) -> dict[str, Any]:
    """One run's figures from its summary JSON (None: the launch wrote none; `failure` says why); probe_ms: the
    cycle probe before and after the run.

    met: the run completed, every drone's planner at the mission's rate (within RATE_TOLERANCE) and the
    run's p95 latency at or under the target."""
    if summary is None:
        return {"run": run, "completed": False, "failure": failure, "steal": steal, "probe_ms": probe_ms,
                "met": False}
    hz = summary.get("planner_hz") or {}
    latency = summary.get("latency_ms") or {}
    p95 = latency.get("p95")
    planning = (latency.get("stages") or {}).get("planning") or {}
    hz_min = hz.get("min")
    completed = bool(summary.get("completed"))
    met = (completed and hz_min is not None and hz_min >= planner_hz * (1 - RATE_TOLERANCE)
           and p95 is not None and p95 <= latency_target_ms)
    return {"run": run, "completed": completed, "failure": failure,
            "phases": [{"name": p.get("name"), "coverage": p.get("coverage")} for p in summary.get("phases", [])],
            "planner_hz_min": hz_min, "planner_hz_mean": hz.get("mean"),
            "latency_ms_p50": latency.get("p50"), "latency_ms_p95": p95,
            "latency_stages_ms_p95": {stage: v.get("p95") for stage, v in (latency.get("stages") or {}).items()},
            "planning_ms_p50": planning.get("p50"), "planning_cpu_ms_p50": planning.get("cpu_p50"),
            "collisions": summary.get("collisions"), "min_separation_m": summary.get("min_separation_m"),
            "closest_pair": summary.get("closest_pair"), "closest_at_sim_s": summary.get("closest_at_sim_s"),
            "mission_wall_time_s": summary.get("wall_time_s"), "steal": steal, "probe_ms": probe_ms, "met": met}


def _median(values: Sequence[float | None]) -> float | None:
    present = [v for v in values if v is not None]
    return statistics.median(present) if present else None


def run_summary(rows: Sequence[dict[str, Any]]) -> dict[str, Any]:
    """How many runs met the target, and the medians over the runs."""
    return {"runs": len(rows), "met": sum(r["met"] for r in rows), "completed": sum(r["completed"] for r in rows),
            "latency_ms_p95_median": _median([r.get("latency_ms_p95") for r in rows]),
            "latency_ms_p50_median": _median([r.get("latency_ms_p50") for r in rows]),
            "steal_median": _median([r["steal"] for r in rows])}


def steal_text(steal: float | None) -> str:
    """A run's steal as a percentage, '–' where there is no reading."""
    return "–" if steal is None else f"{100 * steal:.1f} %"


def wallclock_markdown(rows: Sequence[dict[str, Any]], protocol: WallclockProtocol, command: str) -> str:
    def coverage(r: dict[str, Any]) -> str:
        return ", ".join(f"{p['name']} {number(p['coverage'], 3)}" for p in r.get("phases", [])) or "–"

    def stages(r: dict[str, Any]) -> str:
        p95 = r.get("latency_stages_ms_p95") or {}
        return " / ".join(number(p95.get(stage), 1) for stage in LATENCY_STAGES)

    def computing(r: dict[str, Any]) -> str:
        return f"{number(r.get('planning_cpu_ms_p50'), 1)} / {number(r.get('planning_ms_p50'), 1)}"

    def probe(r: dict[str, Any]) -> str:
        return " / ".join(number(ms, 1) for ms in r.get("probe_ms") or (None, None))

    def closest(r: dict[str, Any]) -> str:
        """'0 (0.612: cf3-cf4 at 21.4)': where to look in a recording of the run."""
        pair, at = r.get("closest_pair"), r.get("closest_at_sim_s")
        where = f": {'-'.join(pair)} at {number(at, 1)}" if pair else ""
        return f"{r.get('collisions', '–')} ({number(r.get('min_separation_m'), 3)}{where})"

    table = markdown_table(
        ["run", "completed (coverage per phase)", "planner Hz min", "latency ms p50 / p95",
         "p95 by stage ms: tracking / planning / delivery", "planning p50 ms: computing / in all",
         "collisions (min sep. m: pair at sim s)", "steal",
         "cycle probe ms before / after", "met"],
        [[str(r["run"]), ("yes: " if r["completed"] else "no: ") + (r["failure"] or coverage(r)),
          number(r.get("planner_hz_min")),
          f"{number(r.get('latency_ms_p50'), 1)} / {number(r.get('latency_ms_p95'), 1)}", stages(r), computing(r),
          closest(r), steal_text(r["steal"]), probe(r),
          "yes" if r["met"] else "no"]
         for r in rows])
    s = run_summary(rows)
    return (f"# Wall clock: {protocol.mission}\n\n`{command}`\n\n{table}\n\n"
            f"Target: every planner at the mission's rate, p95 latency <= {protocol.latency_target_ms:g} ms. "
            f"Met in {s['met']} of {s['runs']} runs; median p95 {number(s['latency_ms_p95_median'], 1)} ms. "
            f"Cycle probe: the median of {PROBE_CYCLES} planning cycles of one worker's share ({PROBE.agents} drones, "
            f"K {PROBE.samples}, H {PROBE.horizon}) on one thread, timed just before and just after the run.\n")


def bench(protocol: WallclockProtocol, mission: Mission, out: Path, *, command: str,
          on_run: Callable[[dict[str, Any]], None] | None = None) -> dict[str, Any]:
    """Fly `mission` (loaded from protocol.mission) the protocol's runs, one after another, and write
    DIR/wallclock.json and DIR/wallclock.md -> the payload. Each run's summary and process logs stay in
    DIR/runs/<n>/."""
    began = time.perf_counter()
    rows = []
    for run in range(1, protocol.runs + 1):
        run_dir = out / "runs" / str(run)
        run_dir.mkdir(parents=True, exist_ok=True)
        summary_path = run_dir / "summary.json"
        summary_path.unlink(missing_ok=True)
        probe_before = cycle_probe_ms()
        before = read_cpu_times()
        with open(run_dir / "launch.log", "wb") as log:
            done = subprocess.run(launch_argv(protocol, summary_path, run_dir / "logs"), stdout=log,
                                  stderr=subprocess.STDOUT, check=False)
        steal = steal_share(before, read_cpu_times())
        probe = (probe_before, cycle_probe_ms())
        summary, failure = _read_summary(summary_path)
        if done.returncode != 0:
            failure = f"gs launch exited {done.returncode} (its output: {run_dir / 'launch.log'})"
        row = run_row(run, summary, steal, mission.clock.planner_hz, protocol.latency_target_ms, failure, probe)
        rows.append(row)
        if on_run is not None:
            on_run(row)
    payload = {"experiment": "wallclock", "command": command,
               "protocol": {**asdict(protocol), "mission": str(protocol.mission),
                            "planner_hz": mission.clock.planner_hz},
               "rows": rows, "summary": run_summary(rows), "wall_time_s": time.perf_counter() - began}
    write_results(out, "wallclock", payload, wallclock_markdown(rows, protocol, command))
    return payload


def _read_summary(path: Path) -> tuple[dict[str, Any] | None, str | None]:
    """(the run's summary, None) or (None, why there is none)."""
    try:
        return json.loads(path.read_text()), None
    except FileNotFoundError:
        return None, "no summary written"
    except (OSError, ValueError) as err:
        return None, f"unreadable summary {path}: {err}"


def check_protocol(protocol: WallclockProtocol) -> WallclockProtocol:
    """Bad flags as the CLI names them, before anything is started."""
    if not protocol.latency_target_ms > 0:
        raise InputError(f"expected a positive number, found {protocol.latency_target_ms}", where="--latency-target-ms")
    if not protocol.timeout_s >= 1:
        raise InputError(f"expected at least 1 s, found {protocol.timeout_s}", where="--timeout")
    return protocol
