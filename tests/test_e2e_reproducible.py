"""End to end: two lockstep runs of the same mission give the same summary (real processes, zenoh on loopback).

Six worker processes, one drone each, race each other every tick: whose plan of tick k reaches whom before they
plan tick k, who hears a phase's pattern before the tick it was published on, how fast the workers come up before
the takeoff. Lockstep must make none of that show in the results."""

from __future__ import annotations

import pytest

from e2e_support import Launched

pytestmark = [pytest.mark.e2e, pytest.mark.slow]

FIGURES = ("name", "start_s", "end_s", "coverage", "uniformity", "pattern_score", "agents_alive", "ended_by")


def _run(tmp_path) -> dict:
    with Launched("tests/data/e2e/two_phase.yaml", tmp_path) as run:
        rc, output, summary = run.finish()
    assert rc == 0, output + run.logs()
    return summary


def test_two_lockstep_runs_of_a_mission_give_the_same_summary(tmp_path):
    first, second = _run(tmp_path / "first"), _run(tmp_path / "second")
    assert first["completed"] and second["completed"]
    assert [[p[f] for f in FIGURES] for p in first["phases"]] == [[p[f] for f in FIGURES] for p in second["phases"]]
    for figure in ("min_separation_m", "closest_pair", "collisions", "sim_time_s"):
        assert first[figure] == second[figure], figure
