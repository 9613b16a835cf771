"""Operator commands with no mission running: a clear message and exit code 1, never a traceback."""

from __future__ import annotations

import subprocess
import sys

import pytest

from groundstation.bus.session import free_tcp_port

COMMANDS = [["status"], ["status", "--json"], ["kill", "cf3"], ["kill", "cf3", "--crash"], ["land"], ["emergency", "cf1"],
            ["advance"]]


def _gs(*args: str) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-m", "groundstation.cli.main", *args], capture_output=True, text=True,
                          timeout=60)


@pytest.mark.parametrize("command", COMMANDS, ids=lambda c: " ".join(c))
def test_nothing_answers_exit_1_with_a_message(command):
    endpoint = f"tcp/127.0.0.1:{free_tcp_port()}"  # nobody listens there
    done = _gs(*command, "--connect", endpoint, "--timeout", "0.5")
    assert done.returncode == 1, done.stderr
    assert "no mission is running" in done.stderr and endpoint in done.stderr
    assert "Traceback" not in done.stderr + done.stdout


def test_a_bad_argument_is_exit_2():
    done = _gs("kill")  # AGENT missing
    assert done.returncode == 2 and "Traceback" not in done.stderr
    done = _gs("status", "--connect", "not-an-endpoint")
    assert done.returncode == 2 and "--connect" in done.stderr and "Traceback" not in done.stderr
