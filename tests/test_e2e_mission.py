"""End to end: `gs launch` of a 6-drone two-phase mission completes with the expected summary (real processes,
zenoh on loopback, lockstep); `gs status --json` has the fixed fields while it runs."""

from __future__ import annotations

import json

import pytest

from e2e_support import Launched

pytestmark = [pytest.mark.e2e, pytest.mark.slow]

STATUS_FIELDS = {"mission", "phase", "coverage", "drones"}
DRONE_FIELDS = {"name", "state", "position", "alive", "planner_hz", "latency_ms"}


def test_a_six_drone_two_phase_mission_completes_with_the_expected_summary(tmp_path):
    with Launched("tests/data/e2e/two_phase.yaml", tmp_path, "--workers-per-process", "3") as run:
        run.wait_for(lambda s: s.phase == "circle" and all(d.alive for d in s.drones), what="a running phase")
        code, out = run.gs("status", "--json")
        table_code, table = run.gs("status")
        rc, output, summary = run.finish()
        orphans_gone = run.no_orphans()
    assert code == 0, out
    status = json.loads(out)
    assert STATUS_FIELDS <= set(status) and status["mission"] == "e2e_two_phase" and status["clock"] == "lockstep"
    assert status["tick_timeouts"] == 0
    assert len(status["drones"]) == 6 and all(DRONE_FIELDS <= set(d) for d in status["drones"])
    assert all(d["alive"] and d["state"] == "flying" and len(d["position"]) == 3 for d in status["drones"])
    words = " ".join(table.split())  # the console may wrap lines anywhere between words
    assert table_code == 0 and "e2e_two_phase (lockstep clock)" in words and "planner Hz counts" in words, table

    assert rc == 0, output + run.logs()
    assert "Traceback" not in output and orphans_gone
    assert summary["mission"] == "e2e_two_phase" and summary["completed"] is True
    assert [p["name"] for p in summary["phases"]] == ["circle", "square"]
    for phase in summary["phases"]:
        assert phase["converged"] and phase["ended_by"] == "converged" and phase["coverage"] >= 0.9
        assert phase["agents_alive"] == 6 and 0 < phase["uniformity"] <= 1 and phase["pattern_score"] > 0.5
    assert summary["phases"][0]["end_s"] == summary["phases"][1]["start_s"]
    assert summary["survival"] == 1.0 and summary["collisions"] == 0 and summary["min_separation_m"] > 0.4
    assert summary["kills"] == [] and summary["worker_deaths"] == []
    assert summary["sim_time_s"] > summary["phases"][1]["end_s"] > 0 and summary["wall_time_s"] > 0
    assert summary["clock"] == "lockstep" and summary["planner_hz"]["min"] > 0
    assert summary["tick_timeouts"] == {"count": 0, "first": []}  # every tick answered: the run repeats itself
    assert summary["geofence"] == {"count": 0, "first": []}  # no planner sent a drone out of the arena
    assert summary["latency_ms"]["p95"] is not None
