"""End to end: two groups cross through each other without any plan traffic between their planners; each sees
the other only through motion capture, and no two drones come closer than 0.4 m."""

from __future__ import annotations

import re
import threading

import pytest

from e2e_support import Launched
from groundstation.bus import keys
from groundstation.bus.payloads import Plan
from groundstation.bus.subscriber import subscribe

pytestmark = [pytest.mark.e2e, pytest.mark.slow]
GROUP = {"cf1": "red", "cf2": "red", "cf3": "blue", "cf4": "blue"}


def test_groups_cross_without_sharing_plans(tmp_path):
    with Launched("tests/data/e2e/crossing.yaml", tmp_path, "--workers-per-process", "2", hold=True) as run:
        seen: set[tuple[str, str, str]] = set()  # (key's group, key's drone, payload's drone)
        lock = threading.Lock()

        def on_plan(key: str, plan: Plan) -> None:
            with lock:
                seen.add((*keys.owner_of_plan(key), plan.drone))

        sub = subscribe(run.session, keys.ALL_PLANS, Plan, on_plan)
        run.release()  # every plan from the first tick on is seen
        rc, output, summary = run.finish()
        sub.undeclare()
    assert rc == 0, output + run.logs()
    assert summary["completed"] and summary["collisions"] == 0 and summary["min_separation_m"] > 0.4
    with lock:
        assert {d for _, _, d in seen} == set(GROUP)
        assert all(group == GROUP[drone] and drone == payload for group, drone, payload in seen)
    # each worker received plans only on its own group's keys, and only from its own group's drones
    for worker, group in (("w1", "red"), ("w2", "blue")):
        log = (run.log_dir / f"{worker}.log").read_text()
        (line,) = [l for l in log.splitlines() if "plans received:" in l]
        received = re.findall(r"swarm/(\w+)/(\w+)/plan x(\d+)", line)
        assert received and all(g == group and GROUP[d] == group and int(n) > 0 for g, d, n in received), line
