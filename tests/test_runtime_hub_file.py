"""The hub files of running launches: how commands without --connect find the one running mission."""

from __future__ import annotations

import os
import subprocess
import sys

import pytest
from typer.testing import CliRunner

from groundstation.bus.session import free_tcp_port
from groundstation.cli import operator_cmd
from groundstation.cli.main import app
from groundstation.errors import InputError
from groundstation.processes import hub_file


@pytest.fixture
def hubs(tmp_path, monkeypatch):
    folder = tmp_path / "hubs"
    monkeypatch.setattr(hub_file, "hub_dir", lambda: folder)
    monkeypatch.setattr(operator_cmd, "hub_dir", lambda: folder)
    return folder


def _dead_pid() -> int:
    done = subprocess.run([sys.executable, "-c", "import os; print(os.getpid())"], capture_output=True, text=True)
    return int(done.stdout)


def test_each_launch_registers_its_own_file_and_a_dead_launchers_file_is_passed_over(hubs):
    assert hub_file.default_connect() == ()  # no folder yet
    mine = hub_file.register("tcp/127.0.0.1:17001", "demo")
    assert mine.name == str(os.getpid())
    (hubs / str(_dead_pid())).write_text("tcp/127.0.0.1:17002\naero\n")  # its launcher was SIGKILLed
    (hubs / "notes.txt").write_text("not a launch")
    for odd in ("0", "99999999999999999999"):  # os.kill(0, 0) is this process group; 10**20 overflowed os.kill
        (hubs / odd).write_text("tcp/127.0.0.1:17003\nsysu\n")
    assert hub_file.running_launches() == [hub_file.RunningLaunch(os.getpid(), "tcp/127.0.0.1:17001", "demo")]
    assert hub_file.default_connect() == ("tcp/127.0.0.1:17001",)
    assert sorted(p.name for p in hubs.iterdir()) == sorted(["notes.txt", "0", "99999999999999999999",
                                                             str(os.getpid())])  # the dead one's gone


def test_a_file_older_than_the_process_that_now_has_its_pid_is_a_dead_launchers(hubs):
    """The kernel gives a SIGKILLed launcher's pid to a new process: a file written before that process began."""
    path = hub_file.register("tcp/127.0.0.1:17001", "demo")
    os.utime(path, (946684800, 946684800))  # written in 2000, long before this process started
    assert hub_file.running_launches() == [] and not path.exists()


def test_with_two_launches_running_a_command_without_connect_names_both_and_exits_2(hubs, capsys, monkeypatch):
    hub_file.register("tcp/127.0.0.1:17001", "demo")
    (hubs / str(os.getppid())).write_text("tcp/127.0.0.1:17003\naero\n")  # a live process: the test's parent
    with pytest.raises(InputError) as both:
        hub_file.default_connect()
    assert both.value.where == "--connect"
    assert "2 gs launch are running" in str(both.value)
    assert "demo (gs launch pid" in str(both.value) and "--connect tcp/127.0.0.1:17003" in str(both.value)
    from groundstation.cli.main import main

    monkeypatch.setattr(sys, "argv", ["gs", "land"])
    with pytest.raises(SystemExit) as done:
        main()
    err = capsys.readouterr().err
    assert done.value.code == 2 and "give --connect to choose one" in err and "Traceback" not in err


@pytest.mark.parametrize("content", [b"\xff\xfe\x00binary", b"garbage\n", b""])
def test_a_hub_file_that_holds_no_endpoint_is_refused_naming_it(hubs, content):
    hubs.mkdir()
    path = hubs / str(os.getpid())
    path.write_bytes(content)
    with pytest.raises(InputError) as refused:
        hub_file.default_connect()
    assert refused.value.where == str(path) and "not the endpoint of a gs launch" in str(refused.value)


def test_with_no_launch_and_nothing_on_the_fallback_port_a_command_says_so_at_once(hubs, monkeypatch):
    monkeypatch.setattr(operator_cmd, "FALLBACK_PORT", free_tcp_port())  # nobody listens there
    result = CliRunner().invoke(app, ["status", "--timeout", "30"])
    assert result.exit_code == 1
    text = " ".join(result.output.split())
    assert "no mission is running: no gs launch on this machine" in text and str(hubs) in text


def test_a_launch_whose_sequencer_does_not_answer_is_named_rather_than_called_absent(hubs):
    endpoint = f"tcp/127.0.0.1:{free_tcp_port()}"  # nobody listens: as when the sequencer has just exited
    hub_file.register(endpoint, "demo")
    result = CliRunner().invoke(app, ["land", "--timeout", "0.3"])
    text = " ".join(result.output.split())
    assert result.exit_code == 1 and "no mission is running" not in text
    assert f"the sequencer of demo (gs launch pid {os.getpid()}, --connect {endpoint}) did not answer" in text
