"""End to end: `gs launch` on an invalid mission exits 2 naming the field, with no traceback, before anything starts."""

from __future__ import annotations

import subprocess

import pytest

from e2e_support import GS

pytestmark = pytest.mark.e2e


def test_an_invalid_mission_exits_2_and_starts_nothing(tmp_path):
    bad = tmp_path / "bad.yaml"
    text = open("tests/data/e2e/two_phase.yaml").read().replace("coverage: 0.9, hold_s: 1.0}\n    timeout_s: 25\n  - name: square",
                                                                 "coverage: 1.9, hold_s: 1.0}\n    timeout_s: 25\n  - name: square")
    bad.write_text(text)
    logs = tmp_path / "logs"
    done = subprocess.run([*GS, "launch", str(bad), "--headless", "--log-dir", str(logs)], capture_output=True,
                          text=True, timeout=120)
    assert done.returncode == 2
    assert "phases[0].trigger" in done.stderr and "coverage" in done.stderr
    assert "Traceback" not in done.stderr + done.stdout
    assert not logs.exists()  # no process was started
