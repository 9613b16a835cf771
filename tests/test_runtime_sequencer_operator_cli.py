"""Operator commands with no mission running: a clear message and exit code 1, never a traceback."""

from __future__ import annotations

import dataclasses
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


REFUSED = [
    (["kill", ""], "AGENT"), (["kill", "cf1", "3cf"], "AGENT"), (["land", "cf1", "a b"], "DRONE"),
    (["emergency", "cf1/x"], "DRONE"),
    (["worker", "--mission", "mission_files/demo.yaml", "--drone", "cf1", "--worker-id", "bad id/x"], "--worker-id"),
    (["worker", "--mission", "mission_files/demo.yaml", "--drone", "cf1", "--device", "meta"], "--device"),
    (["sim", "mission_files/demo.yaml", "--max-ticks", "0"], "--max-ticks"),
    (["sim", "mission_files/demo.yaml", "--tick-timeout", "-1"], "--tick-timeout"),
    (["sim", "mission_files/demo.yaml", "--start-timeout", "-1"], "--start-timeout"),
    (["tracker", "mission_files/demo.yaml", "--listen", "garbage"], "--listen"),
    (["radio", "mission_files/demo.yaml", "--connect", "tcp/127.0.0.1:99999"], "--connect"),
    (["dashboard", "--grpc-port", "70000"], "--grpc-port"),
    (["dashboard", "serve", "x.rrd", "--web-port", "0"], "--web-port"),
]


@pytest.mark.parametrize(("argv", "flag"), REFUSED, ids=lambda v: " ".join(v) if isinstance(v, list) else v)
def test_a_bad_value_is_refused_naming_it_before_anything_starts(monkeypatch, capsys, argv, flag):
    from groundstation.cli.main import main

    monkeypatch.setattr(sys, "argv", ["gs", *argv])
    with pytest.raises(SystemExit) as done:
        main()
    err = capsys.readouterr().err
    assert done.value.code == 2 and flag in err and "Traceback" not in err, err


def _status_of(report):
    """`gs status` and `gs status --json` against a stand-in sequencer on the real bus that answers with `report`."""
    from groundstation.bus import keys
    from groundstation.bus.query import serve
    from groundstation.bus.session import close_quietly, open_session

    endpoint = f"tcp/127.0.0.1:{free_tcp_port()}"
    session = open_session(listen=[endpoint])
    try:
        queryable = serve(session, keys.CMD_STATUS, None, lambda key, _: report)
        shown = CliRunner().invoke(app, ["status", "--connect", endpoint, "--timeout", "5"])
        as_json = CliRunner().invoke(app, ["status", "--json", "--connect", endpoint, "--timeout", "5"])
        queryable.undeclare()
    finally:
        close_quietly(session)
    return shown, as_json


def test_status_shows_the_latency_by_stage_when_the_sequencer_reports_it():
    """A stand-in sequencer on the real bus answers gs/cmd/status with a wall-clock run's report."""
    import json

    from groundstation.bus.payloads import DroneStatus, LatencyStage, StatusReport

    report = StatusReport(mission="aero", phase="A", phase_index=0, stamp_s=9.0, coverage=0.93, uniformity=0.8,
                          pattern_score=1.0, drones=[DroneStatus(name="cf1", state="flying", position=[0, 0, 1],
                                                                 alive=True, planner_hz=10.0, latency_ms=31.0,
                                                                 worker="w1")],
                          latency_stages=[LatencyStage(stage="tracking", p50_ms=6.3, p95_ms=15.1),
                                          LatencyStage(stage="planning", p50_ms=22.8, p95_ms=38.9, cpu_p50_ms=9.7,
                                                       cpu_p95_ms=14.2),
                                          LatencyStage(stage="delivery", p50_ms=8.3, p95_ms=15.6)], clock="realtime")
    shown, as_json = _status_of(report)
    assert shown.exit_code == 0, shown.output
    assert shown.output.startswith("mission aero (realtime clock), phase A") and "lockstep" not in shown.output
    assert ("tracking 6.3 / 15.1, planning 22.8 / 38.9 (computing 9.7 / 14.2), delivery 8.3 / 15.6"
            in " ".join(shown.output.split()))
    assert as_json.exit_code == 0, as_json.output
    assert json.loads(as_json.output)["clock"] == "realtime"
    assert json.loads(as_json.output)["latency_stages"] == {
        "tracking": {"p50": 6.3, "p95": 15.1}, "planning": {"p50": 22.8, "p95": 38.9, "cpu_p50": 9.7, "cpu_p95": 14.2},
        "delivery": {"p50": 8.3, "p95": 15.6}}


def test_status_says_when_lockstep_ticks_went_on_without_every_answer():
    """A stand-in sequencer on the real bus reports two tick timeouts: the table warns, --json counts them."""
    import json

    from groundstation.bus.payloads import StatusReport

    report = StatusReport(mission="aero", phase="A", phase_index=0, stamp_s=9.0, coverage=0.93, uniformity=0.8,
                          pattern_score=1.0, drones=[], clock="lockstep", tick_timeouts=2)
    shown, as_json = _status_of(report)
    assert shown.exit_code == 0 and "2 tick(s) went on without every answer" in " ".join(shown.output.split())
    assert json.loads(as_json.output)["tick_timeouts"] == 2


def test_status_says_when_setpoints_were_held_at_the_geofence():
    import json

    from groundstation.bus.payloads import StatusReport

    report = StatusReport(mission="aero", phase="A", phase_index=0, stamp_s=9.0, coverage=0.93, uniformity=0.8,
                          pattern_score=1.0, drones=[], clock="realtime", geofence_holds=3)
    shown, as_json = _status_of(report)
    assert "geofence: 3 time(s) a drone's setpoints left the arena" in " ".join(shown.output.split())
    assert json.loads(as_json.output)["geofence_holds"] == 3
    calm, _ = _status_of(dataclasses.replace(report, geofence_holds=0))
    assert "geofence" not in calm.output


def test_status_shows_each_links_ack_rate_and_names_the_drones_whose_links_reported_errors():
    import json

    from groundstation.bus.payloads import DroneStatus, StatusReport

    def drone(name: str, ack_rate: float | None, errors: int) -> DroneStatus:
        return DroneStatus(name=name, state="flying", position=[0, 0, 1], alive=True, planner_hz=10.0, latency_ms=20.0,
                           worker="w1", ack_rate=ack_rate, link_errors=errors)

    report = StatusReport(mission="hw", phase="A", phase_index=0, stamp_s=9.0, coverage=0.93, uniformity=0.8,
                          pattern_score=1.0, drones=[drone("cf1", 0.97, 0), drone("cf2", None, 4)], clock="realtime")
    shown, as_json = _status_of(report)
    text = " ".join(shown.output.split())
    assert "radio: cf2 (4) reported link errors" in text
    cells = {row[0]: row for row in ([c.strip() for c in line.split("│")[1:-1]] for line in shown.output.splitlines()
                                     if line.startswith("│ cf"))}
    assert cells["cf1"][6] == "0.97" and cells["cf2"][6] == "- 4 err"
    assert [(d["ack_rate"], d["link_errors"]) for d in json.loads(as_json.output)["drones"]] == [(0.97, 0), (None, 4)]
    odd, _ = _status_of(dataclasses.replace(report, mission="demo[/]", phase="[b]", drones=[drone("[/]", 1.0, 2)]))
    assert odd.exit_code == 0 and "mission demo[/]" in odd.output and "radio: [/] (2)" in odd.output  # not markup
    calm, _ = _status_of(dataclasses.replace(report, drones=[drone("cf1", 1.0, 0)]))
    assert "link errors" not in calm.output and "1.00" in calm.output


def test_gs_version_names_the_installed_package():
    from importlib.metadata import version

    result = CliRunner().invoke(app, ["--version"])
    assert result.exit_code == 0 and result.output == f"gs (swarm-groundstation) {version('swarm-groundstation')}\n"


def test_a_command_tells_the_sequencer_how_long_its_asker_waits():
    """The sequencer drops a command it has not taken by then: the refusal must reach `gs` before it gives up."""
    from groundstation.bus import keys
    from groundstation.bus.payloads import CommandReply, DronesCommand, KillCommand
    from groundstation.bus.query import serve
    from groundstation.bus.session import close_quietly, open_session

    endpoint = f"tcp/127.0.0.1:{free_tcp_port()}"
    session = open_session(listen=[endpoint])
    asked = []

    def answer(_key, request):
        asked.append(request)
        return CommandReply(ok=True, message="ok")

    try:
        served = [serve(session, keys.CMD_LAND, DronesCommand, answer), serve(session, keys.CMD_KILL, KillCommand, answer)]
        assert CliRunner().invoke(app, ["land", "--connect", endpoint, "--timeout", "3"]).exit_code == 0
        assert CliRunner().invoke(app, ["kill", "cf1", "--connect", endpoint, "--timeout", "0.5"]).exit_code == 0
        for queryable in served:
            queryable.undeclare()
    finally:
        close_quietly(session)
    # what is left of --timeout 3 and 0.5 when each was asked, less the reply's way back
    assert 1.9 < asked[0].wait_s <= 2.0 and 0.2 < asked[1].wait_s <= 0.25


def test_a_timeout_past_what_a_command_may_wait_is_refused_naming_it(capsys, monkeypatch):
    from groundstation.cli.main import main

    monkeypatch.setattr(sys, "argv", ["gs", "land", "--timeout", "700", "--connect", "tcp/127.0.0.1:1"])
    with pytest.raises(SystemExit) as done:
        main()
    err = capsys.readouterr().err
    assert done.value.code == 2 and "--timeout" in err and "Traceback" not in err
