"""End to end: `gs kill` (land) and `gs kill --crash` during a run; the rest re-cover the shrunken pattern.
Then Ctrl-C: every drone lands, every process stops, no traceback, no orphan."""

from __future__ import annotations

import signal
import threading

import pytest

from e2e_support import Launched
from groundstation.bus import keys
from groundstation.bus.payloads import PatternUpdate, SimTruth
from groundstation.bus.subscriber import subscribe

pytestmark = [pytest.mark.e2e, pytest.mark.slow]


def test_killed_drones_leave_the_swarm_and_the_rest_re_cover_then_ctrl_c_lands_everyone(tmp_path):
    with Launched("tests/data/e2e/heal.yaml", tmp_path, hold=True) as run:
        patterns: list[PatternUpdate] = []
        last_truth: list[SimTruth] = []
        lock = threading.Lock()
        subs = [subscribe(run.session, keys.MISSION_PATTERN, PatternUpdate, lambda _k, p: patterns.append(p)),
                subscribe(run.session, keys.SIM_TRUTH, SimTruth, lambda _k, t: last_truth.__setitem__(slice(None), [t]))]
        run.release()  # the heal phase's first pattern is seen
        run.wait_for(lambda s: s.phase == "heal" and all(d.alive for d in s.drones), what="the heal phase")
        land = run.gs("kill", "cf2")
        crash = run.gs("kill", "cf5", "--crash")
        healed = run.wait_for(lambda s: s.coverage is not None and s.coverage >= 0.9
                              and sum(d.alive for d in s.drones) == 4 and s.stamp_s > 0, timeout_s=60,
                              what="the four left to re-cover the circle")
        run.process.send_signal(signal.SIGINT)
        rc, output, summary = run.finish()
        for sub in subs:
            sub.undeclare()
        orphans_gone = run.no_orphans()
    assert land[0] == 0 and "cf2 lands" in land[1]
    assert crash[0] == 0 and "killed" in crash[1]
    states = {d.name: d for d in healed.drones}
    assert states["cf2"].state == "killed" and not states["cf2"].alive
    assert states["cf5"].state == "killed" and not states["cf5"].alive and states["cf5"].worker is None
    sizes = [p.groups["default"].agents for p in patterns if p.phase_name == "heal"]
    assert sizes[0] == 6 and sizes[-1] == 4  # the pattern rescaled to the four left
    assert rc == 130 and "Traceback" not in output and orphans_gone
    assert summary["completed"] is False
    assert [(k["drone"], k["mode"]) for k in summary["kills"]] == [("cf2", "land"), ("cf5", "crash")]
    crashed_worker = summary["kills"][1]["worker"]
    assert [(w["worker"], w["drones"]) for w in summary["worker_deaths"]] == [(crashed_worker, ["cf5"])]
    assert f"worker_lost: worker {crashed_worker} is gone (planned cf5; cf5 killed by crash)" in output
    heal = summary["phases"][-1]
    assert heal["name"] == "heal" and heal["ended_by"] == "aborted" and heal["agents_alive"] == 4
    assert summary["collisions"] == 0
    assert summary["tick_timeouts"]["count"] == 0, summary["tick_timeouts"]  # no tick waited on a dead worker
    with lock:
        assert all(p[2] < 0.1 for p in last_truth[0].positions.values())  # everyone landed before the sim stopped
    for log in run.log_dir.glob("*.log"):
        assert "Traceback" not in log.read_text(errors="replace"), log.name
