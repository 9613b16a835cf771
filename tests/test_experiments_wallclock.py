"""`gs bench wallclock`: the steal reading, one run's row and its target, and one real run end to end."""

import json
import sys

import pytest

import torch

from groundstation.experiments.wallclock import (CpuTimes, WallclockProtocol, cycle_probe_ms, launch_argv,
                                                 read_cpu_times, run_row, run_summary, steal_share, wallclock_markdown)

PROC_STAT = "cpu  4705 356 584 3699176 23060 0 277 120 0 0\ncpu0 1393280 32966 572056 13343292 0 0 0 0 0 0\n"


def test_cpu_times_are_read_from_the_cpu_line_of_proc_stat(tmp_path):
    stat = tmp_path / "stat"
    stat.write_text(PROC_STAT)
    assert read_cpu_times(stat) == CpuTimes(total=4705 + 356 + 584 + 3699176 + 23060 + 0 + 277 + 120, steal=120)


@pytest.mark.parametrize("text", ["", "intr 1 2 3\n", "cpu 1 2 3\n", "cpu a b c d e f g h\n"])
def test_a_missing_or_foreign_proc_stat_gives_no_reading(tmp_path, text):
    stat = tmp_path / "stat"
    stat.write_text(text)
    assert read_cpu_times(stat) is None
    assert read_cpu_times(tmp_path / "absent") is None


def test_steal_is_the_hypervisors_share_of_the_cpu_time_between_two_readings():
    assert steal_share(CpuTimes(1000, 10), CpuTimes(3000, 60)) == pytest.approx(0.025)
    assert steal_share(None, CpuTimes(3000, 60)) is None
    assert steal_share(CpuTimes(1000, 10), CpuTimes(1000, 10)) is None


def _summary(p95: float, hz_min: float, completed: bool = True) -> dict:
    return {"completed": completed, "phases": [{"name": "A", "coverage": 0.95}], "collisions": 0,
            "min_separation_m": 0.6, "closest_pair": ["cf3", "cf4"], "closest_at_sim_s": 21.43, "wall_time_s": 25.0,
            "planner_hz": {"min": hz_min, "mean": 10.0},
            "latency_ms": {"p50": 25.0, "p95": p95, "stages": {"tracking": {"p50": 4.0, "p95": 8.0},
                                                             "planning": {"p50": 11.0, "p95": 19.0,
                                                                          "cpu_p50": 7.5, "cpu_p95": 9.0},
                                                             "delivery": {"p50": 6.0, "p95": 9.5}}}}


@pytest.mark.parametrize(("p95", "hz_min", "completed", "met"), [
    (49.9, 10.0, True, True), (50.0, 9.99, True, True),  # 9.99 Hz: a 20-cycle window of a 10 Hz planner
    (50.1, 10.0, True, False), (30.0, 9.9, True, False), (30.0, 10.0, False, False)])
def test_a_run_meets_the_target_only_when_complete_at_the_rate_and_under_the_latency(p95, hz_min, completed, met):
    row = run_row(3, _summary(p95, hz_min, completed), 0.01, planner_hz=10.0, latency_target_ms=50.0)
    assert row["met"] is met
    assert (row["run"], row["latency_ms_p95"], row["planner_hz_min"], row["steal"]) == (3, p95, hz_min, 0.01)
    assert row["phases"] == [{"name": "A", "coverage": 0.95}]
    assert row["latency_stages_ms_p95"] == {"tracking": 8.0, "planning": 19.0, "delivery": 9.5}
    assert (row["planning_cpu_ms_p50"], row["planning_ms_p50"]) == (7.5, 11.0)


def test_a_run_without_a_summary_is_kept_with_the_reason():
    row = run_row(1, None, None, planner_hz=10.0, latency_target_ms=50.0, failure="gs launch exited 2")
    assert row == {"run": 1, "completed": False, "failure": "gs launch exited 2", "steal": None, "probe_ms": None,
                   "met": False}
    assert run_summary([row, run_row(2, _summary(40.0, 10.0), 0.0, 10.0, 50.0)])["met"] == 1


def test_the_table_shows_each_runs_p95_by_stage_and_dashes_where_a_run_has_none():
    rows = [run_row(1, _summary(40.0, 10.0), 0.0, 10.0, 50.0, probe_ms=(9.04, 12.5)),
            run_row(2, None, None, 10.0, 50.0, failure="gs launch exited 2")]
    lines = wallclock_markdown(rows, WallclockProtocol(), "gs bench wallclock").splitlines()
    assert "tracking / planning / delivery" in lines[4] and "cycle probe ms before / after" in lines[4]
    assert "planning p50 ms: computing / in all" in lines[4]
    assert "| 8.0 / 19.0 / 9.5 | 7.5 / 11.0 |" in lines[6] and "| 9.0 / 12.5 |" in lines[6]
    assert "| 0 (0.600: cf3-cf4 at 21.4) |" in lines[6]
    assert "| – / – / – | – / – |" in lines[7] and "| – (–) |" in lines[7]


def test_the_cycle_probe_times_a_planning_cycle_on_one_thread_and_leaves_the_thread_count():
    threads = torch.get_num_threads()
    assert cycle_probe_ms(2) > 0.0
    assert torch.get_num_threads() == threads


def test_each_run_is_a_realtime_headless_launch_with_the_protocols_flags(tmp_path):
    argv = launch_argv(WallclockProtocol(samples=None), tmp_path / "s.json", tmp_path / "logs")
    assert argv[:4] == [sys.executable, "-m", "groundstation.cli.main", "launch"]
    assert {"--realtime", "--headless"} <= set(argv) and "--samples" not in argv
    assert argv[argv.index("--workers-per-process") + 1] == "5"
    assert "--samples" in launch_argv(WallclockProtocol(samples=128), tmp_path / "s.json", tmp_path / "logs")


@pytest.mark.e2e
@pytest.mark.slow
def test_one_wall_clock_run_end_to_end_writes_its_figures(tmp_path, monkeypatch):
    """The real launcher in wall-clock time: what the row holds, not how fast (that is the benchmark's table)."""
    from groundstation.cli.main import main

    out = tmp_path / "wc"
    args = ["bench", "wallclock", "--mission", "tests/data/e2e/two_phase.yaml", "--runs", "1",
            "--workers-per-process", "6", "--samples", "64", "--timeout", "120", "--out", str(out)]
    monkeypatch.setattr(sys, "argv", ["gs", *args])
    with pytest.raises(SystemExit) as done:
        main(args)
    assert done.value.code in (0, None)
    data = json.loads((out / "wallclock.json").read_text())
    (row,) = data["rows"]
    assert data["experiment"] == "wallclock" and data["protocol"]["planner_hz"] == 10
    assert row["failure"] is None, (out / "runs" / "1" / "launch.log").read_text()
    assert row["planner_hz_min"] > 0 and 0 < row["latency_ms_p50"] <= row["latency_ms_p95"]
    stages = row["latency_stages_ms_p95"]  # each stage measured, none longer than the whole
    assert set(stages) == {"tracking", "planning", "delivery"}
    assert all(0 < ms <= row["latency_ms_p95"] for ms in stages.values()), stages
    assert 0 < row["planning_cpu_ms_p50"] <= row["planning_ms_p50"]  # of each cycle's time, part on the CPU
    assert row["steal"] is None or 0.0 <= row["steal"] < 1.0
    assert len(row["probe_ms"]) == 2 and all(ms > 0 for ms in row["probe_ms"])
    assert (out / "runs" / "1" / "summary.json").exists() and (out / "wallclock.md").read_text().startswith("# Wall")
    launch_log = " ".join((out / "runs" / "1" / "launch.log").read_text().split())  # as wrapped to the terminal
    assert "latency over the run by stage, p50 / p95 ms: tracking" in launch_log and "(computing " in launch_log
