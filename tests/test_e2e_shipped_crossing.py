"""End to end, the shipped crossing.yaml as it is (12 drones, K = 1024, CVaR avoidance): both phases converge.

It once stopped converging without any test noticing (a change of the default neighbour roll-forward grew the
CVaR risk inside each group until two drones of six stayed outside their circle and the form phase hit its
cap): the 4-drone crossing of test_e2e_crossing.py uses the distance potential and could not see it.
"""

from __future__ import annotations

import pytest

from e2e_support import Launched

pytestmark = [pytest.mark.e2e, pytest.mark.slow]


def test_the_shipped_crossing_mission_converges_in_both_phases(tmp_path):
    with Launched("mission_files/crossing.yaml", tmp_path, "--workers-per-process", "6") as run:
        rc, output, summary = run.finish()
    assert rc == 0, output + run.logs()
    assert summary["completed"] and summary["collisions"] == 0 and summary["min_separation_m"] > 0.4
    assert [(p["name"], p["ended_by"]) for p in summary["phases"]] == [("form", "converged"), ("cross", "converged")]
