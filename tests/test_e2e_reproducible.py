"""End to end: two lockstep runs of the same mission fly the same trajectories (real processes, zenoh on loopback).

Six worker processes, one drone each, race each other every tick: whose plan of tick k reaches whom before they
plan tick k, who hears a phase's pattern before the tick it was published on, how fast the workers come up before
the takeoff, when a killed drone's land request and its dropped token reach each worker. The drones start inside
the distance the collision term keeps, so every cycle plans on the neighbours' shared plans. Lockstep must make
none of that show: the sim's true positions of every tick are compared, bit for bit."""

from __future__ import annotations

import threading

import numpy as np
import pytest

from e2e_support import Launched
from groundstation.bus import keys
from groundstation.bus.payloads import SimTruth

pytestmark = [pytest.mark.e2e, pytest.mark.slow]

MISSION = "tests/data/e2e/dense.yaml"


def _run(tmp_path) -> tuple[dict, dict[int, dict[str, np.ndarray]]]:
    truth: dict[int, dict[str, np.ndarray]] = {}
    lock = threading.Lock()

    def on_truth(sample) -> None:
        frame = SimTruth.decode(sample.payload.to_bytes())
        with lock:
            truth[frame.tick] = frame.positions

    with Launched(MISSION, tmp_path, hold=True) as run:
        sub = run.session.declare_subscriber(keys.SIM_TRUTH, on_truth)
        run.release()
        rc, output, summary = run.finish()
        sub.undeclare()
    assert rc == 0, output + run.logs()
    return summary, truth


def test_two_lockstep_runs_of_a_mission_fly_the_same_trajectories(tmp_path):
    (first, first_truth), (second, second_truth) = _run(tmp_path / "first"), _run(tmp_path / "second")
    assert first["completed"] and second["completed"]
    for summary in (first, second):  # a tick that went on unanswered would depend on the host's speed
        assert summary["tick_timeouts"]["count"] == 0, summary["tick_timeouts"]
    assert [k["drone"] for k in first["kills"]] == ["cf2"]
    assert first["sim_time_s"] == second["sim_time_s"]
    # sim/truth may drop a sample under load (DROP): compare the ticks both runs heard, most of the flight
    for truth in (first_truth, second_truth):
        assert len(truth) >= 0.9 * (max(truth) + 1) and len(truth) > 100
    ticks = sorted(set(first_truth) & set(second_truth))
    for tick in ticks:
        a, b = first_truth[tick], second_truth[tick]
        assert a.keys() == b.keys(), tick
        for drone in a:
            assert np.array_equal(a[drone], b[drone]), (tick, drone, a[drone], b[drone])
    assert first["min_separation_m"] == second["min_separation_m"]
    assert [p["coverage"] for p in first["phases"]] == [p["coverage"] for p in second["phases"]]
