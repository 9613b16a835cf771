"""Operator commands with no mission running: a clear message and exit code 1, never a traceback."""

from __future__ import annotations

import subprocess
import sys

import pytest
from typer.testing import CliRunner

from groundstation.bus.session import free_tcp_port
from groundstation.cli.main import app
from groundstation.errors import InputError

COMMANDS = [["status"], ["status", "--json"], ["kill", "cf3"], ["kill", "cf3", "--crash"], ["land"], ["emergency", "cf1"],
            ["advance"]]


@pytest.mark.parametrize("command", COMMANDS, ids=lambda c: " ".join(c))
def test_nothing_answers_exit_1_with_a_message(command):
    endpoint = f"tcp/127.0.0.1:{free_tcp_port()}"  # nobody listens there
    result = CliRunner().invoke(app, [*command, "--connect", endpoint, "--timeout", "0.3"])
    assert result.exit_code == 1 and result.exception is None or isinstance(result.exception, SystemExit)
    assert "no mission is running" in result.output and endpoint in result.output


def test_the_installed_command_says_so_without_a_traceback_and_bad_input_is_refused():
    endpoint = f"tcp/127.0.0.1:{free_tcp_port()}"
    gs = [sys.executable, "-m", "groundstation.cli.main"]
    done = subprocess.run([*gs, "status", "--json", "--connect", endpoint, "--timeout", "0.3"], capture_output=True,
                          text=True, timeout=120)
    assert done.returncode == 1 and "no mission is running" in done.stderr and done.stdout == ""
    assert "Traceback" not in done.stderr
    assert CliRunner().invoke(app, ["kill"]).exit_code == 2  # AGENT missing
    bad = CliRunner().invoke(app, ["status", "--connect", "not-an-endpoint"])
    assert isinstance(bad.exception, InputError) and bad.exception.where == "--connect"  # main(): message, exit 2
