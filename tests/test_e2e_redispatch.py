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


def test_a_killed_workers_drones_are_redispatched_and_never_land(tmp_path):
    with Launched("tests/data/e2e/redispatch.yaml", tmp_path, "--workers-per-process", "2",
                  "--spare-workers", "1", hold=True) as run:
        ticks: dict[str, list[int]] = {}
        heights: dict[str, list[tuple[float, float]]] = {}
        lock = threading.Lock()

        def on_setpoint(_k, sp: Setpoint) -> None:
            with lock:
                ticks.setdefault(sp.drone, []).append(sp.tick)

        def on_truth(_k, truth: SimTruth) -> None:
            with lock:
                for d, p in truth.positions.items():
                    heights.setdefault(d, []).append((truth.t_s, float(p[2])))

        subs = [subscribe(run.session, keys.ALL_SETPOINTS, Setpoint, on_setpoint),
                subscribe(run.session, keys.SIM_TRUTH, SimTruth, on_truth)]
        run.release()
        before = run.wait_for(lambda s: s.phase == "heal" and all(d.alive for d in s.drones), what="the heal phase")
        victim = next(d.worker for d in before.drones if d.name == "cf3")
        orphans = [d.name for d in before.drones if d.worker == victim]
        (answer,) = call(run.session, keys.worker(victim), None, WorkerAnnouncement, timeout=5.0)
        with lock:
            killed_at = heights["cf3"][-1][0]
        os.kill(answer.reply.pid, signal.SIGKILL)
        after = run.wait_for(lambda s: all(d.alive and d.worker not in (None, victim) for d in s.drones),
                             timeout_s=30, what=f"{', '.join(orphans)} planned by another worker")
        rc, output, summary = run.finish()
        for sub in subs:
            sub.undeclare()
    assert len(orphans) == 2
    owners = {d.name: d.worker for d in after.drones}
    assert len({owners[d] for d in orphans}) == 1  # the spare room of one worker took both
    assert all(owners[d] == next(b.worker for b in before.drones if b.name == d)
               for d in owners if d not in orphans)  # the others kept their worker
    assert rc == 0, output + run.logs()
    assert summary["completed"] and summary["collisions"] == 0
    assert {(r["drone"], r["from"], r["to"]) for r in summary["redispatches"]} == {
        (d, victim, owners[d]) for d in orphans}
    assert [w["worker"] for w in summary["worker_deaths"]] == [victim]
    assert summary["tick_timeouts"]["count"] == 0, summary["tick_timeouts"]  # no tick waited on the dead worker
    heal = summary["phases"][-1]
    assert heal["agents_alive"] == 6 and heal["coverage"] > 0.85  # the formation held through the redispatch
    with lock:
        for drone in orphans:
            seen = sorted(set(t for t in ticks[drone] if t is not None))
            gaps = [b - a for a, b in zip(seen, seen[1:])]
            assert max(gaps) <= 3, f"{drone}: setpoints stopped for {max(gaps)} ticks"  # < 0.5 s: no watchdog hold
            until_end = [z for t, z in heights[drone] if killed_at <= t <= killed_at + 5.0]
            assert min(until_end) > 0.8, f"{drone} descended to {min(until_end):.2f} m"  # it never landed
