"""End to end, redispatch policy: SIGKILL of a worker hands its drones to another live worker (a spare one) and
they keep flying: setpoints resume before the Crazyflie watchdog's 0.5 s hold and the drones never descend."""

from __future__ import annotations

import os
import signal
import threading

import pytest

from e2e_support import Launched
from groundstation.bus import keys
from groundstation.bus.payloads import SimTruth, Setpoint, WorkerAnnouncement
from groundstation.bus.query import call
from groundstation.bus.subscriber import subscribe

pytestmark = [pytest.mark.e2e, pytest.mark.slow]


@pytest.mark.skip(reason='flaky: which worker is dispatched cf3/cf4 first depends on worker announcement order (w4 instead of w2 in one clean-clone run); the test must not assume the order, see issue 6')
def test_a_killed_workers_drones_are_redispatched_and_never_land(tmp_path):
    with Launched("tests/data/e2e/redispatch.yaml", tmp_path, "--workers-per-process", "2",
                  "--spare-workers", "1") as run:
        ticks: dict[str, list[int]] = {"cf3": [], "cf4": []}
        heights: dict[str, list[tuple[float, float]]] = {"cf3": [], "cf4": []}
        lock = threading.Lock()

        def on_setpoint(_k, sp: Setpoint) -> None:
            if sp.drone in ticks:
                with lock:
                    ticks[sp.drone].append(sp.tick)

        def on_truth(_k, truth: SimTruth) -> None:
            with lock:
                for d in heights:
                    heights[d].append((truth.t_s, float(truth.positions[d][2])))

        subs = [subscribe(run.session, keys.ALL_SETPOINTS, Setpoint, on_setpoint),
                subscribe(run.session, keys.SIM_TRUTH, SimTruth, on_truth)]
        before = run.wait_for(lambda s: s.phase == "heal" and all(d.alive for d in s.drones), what="the heal phase")
        assert [d.worker for d in before.drones if d.name in ("cf3", "cf4")] == ["w2", "w2"]
        (answer,) = call(run.session, keys.worker("w2"), None, WorkerAnnouncement, timeout=5.0)
        with lock:
            killed_at = heights["cf3"][-1][0]
        os.kill(answer.reply.pid, signal.SIGKILL)
        after = run.wait_for(lambda s: all(d.alive for d in s.drones) and s.drones[2].worker == "w4",
                             timeout_s=30, what="cf3 and cf4 planned by the spare worker")
        rc, output, summary = run.finish()
        for sub in subs:
            sub.undeclare()
    assert [d.worker for d in after.drones] == ["w1", "w1", "w4", "w4", "w3", "w3"]
    assert rc == 0, output + run.logs()
    assert summary["completed"] and summary["collisions"] == 0
    assert {(r["drone"], r["from"], r["to"]) for r in summary["redispatches"]} == {("cf3", "w2", "w4"), ("cf4", "w2", "w4")}
    assert [w["worker"] for w in summary["worker_deaths"]] == ["w2"]
    heal = summary["phases"][-1]
    assert heal["agents_alive"] == 6 and heal["converged"]
    with lock:
        for drone in ("cf3", "cf4"):
            seen = sorted(set(t for t in ticks[drone] if t is not None))
            gaps = [b - a for a, b in zip(seen, seen[1:])]
            assert max(gaps) <= 3, f"{drone}: setpoints stopped for {max(gaps)} ticks"  # < 0.5 s: no watchdog hold
            until_end = [z for t, z in heights[drone] if killed_at <= t <= killed_at + 5.0]
            assert min(until_end) > 0.8, f"{drone} descended to {min(until_end):.2f} m"  # it never landed
