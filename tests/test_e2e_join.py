"""End to end: a worker started separately with `gs worker --connect` joins a running mission and is dispatched
the drones that had no planner; the mission then flies and completes."""

from __future__ import annotations

import signal
import subprocess

import pytest

from e2e_support import GS, Launched

pytestmark = [pytest.mark.e2e, pytest.mark.slow]


def test_a_worker_that_joins_later_is_dispatched_drones(tmp_path):
    with Launched("tests/data/e2e/two_phase.yaml", tmp_path, "--workers", "1", "--workers-per-process", "3",
                  "--worker-wait-s", "200") as run:
        waiting = run.wait_for(lambda s: s.phase == "waiting" and s.drones[0].worker == "w1", what="w1 dispatched")
        assert [d.worker for d in waiting.drones] == ["w1", "w1", "w1", None, None, None]
        joiner = subprocess.Popen([*GS, "worker", "--workers-per-process", "3", "--worker-id", "joiner",
                                   "--connect", run.endpoint], stdout=subprocess.PIPE, stderr=subprocess.STDOUT)
        try:
            flying = run.wait_for(lambda s: s.phase == "circle" and all(d.alive for d in s.drones),
                                  what="every drone planned")
            rc, output, summary = run.finish()
        finally:
            joiner.send_signal(signal.SIGTERM)
            try:
                joined_output = joiner.communicate(timeout=60)[0].decode(errors="replace")
            except subprocess.TimeoutExpired:
                joiner.kill()  # fail, but leave no worker behind to loop on a dead endpoint
                joiner.communicate()
                raise
    assert [d.worker for d in flying.drones] == ["w1"] * 3 + ["joiner"] * 3
    assert rc == 0, output + run.logs()
    assert summary["completed"] and all(p["converged"] for p in summary["phases"])
    assert joiner.returncode == 0 and "Traceback" not in joined_output
    assert "dispatch cf4, cf5, cf6" in joined_output  # its log: the sequencer's request
