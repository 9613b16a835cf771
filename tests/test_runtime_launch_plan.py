"""Which processes `gs launch` starts for a mission (groundstation.processes.launch.Launcher.plan_children)."""

from __future__ import annotations

from collections import Counter

import pytest
from typer.testing import CliRunner

from groundstation.bus.session import free_tcp_port
from groundstation.cli.main import app, main
from groundstation.mission import load_mission
from groundstation.processes.launch import LaunchOptions, Launcher, check_hub_endpoint, check_wait_for, realtime_advice


def _children(mission: str, **options) -> dict[str, list[str]]:
    launcher = Launcher(load_mission(mission), LaunchOptions(mission=mission, headless=True, **options))
    launcher.plan_children()
    return {child.name: child.argv for child in launcher.children}


def test_a_simulated_mission_gets_the_sim_and_one_worker_per_drone():
    children = _children("mission_files/demo.yaml")
    assert list(children) == ["sim", "radio", "tracker", "w1", "w2", "w3", "w4", "w5", "w6", "sequencer"]
    assert [children[f"w{i}"][children[f"w{i}"].index("--drone") + 1] for i in range(1, 7)] == [
        f"cf{i}" for i in range(1, 7)]


def test_real_drones_get_no_sim_and_workers_batch_as_asked():
    children = _children("mission_files/hardware_demo.yaml", workers_per_process=3)
    assert list(children) == ["radio", "tracker", "w1", "w2", "sequencer"]
    assert [a for a in children["w2"] if a.startswith("cf")] == ["cf4", "cf5", "cf6"]
    # realtime: the worker processes take turns over the planning period
    assert [children[w][children[w].index("--phase") + 1] for w in ("w1", "w2")] == ["0.0000", "0.5000"]


def test_each_worker_process_gets_drones_of_one_group_dealt_over_the_radios():
    aero = _children("mission_files/aero.yaml", workers_per_process=5)
    mission = load_mission("mission_files/aero.yaml")
    radio = {r.name: r.radio_uri.dongle for r in mission.drones}
    hosted = [[a for a in aero[w] if a.startswith("cf")] for w in ("w1", "w2", "w3")]
    assert sorted(d for drones in hosted for d in drones) == sorted(radio)
    # a worker's five setpoints leave together: over the three radios, at most two wait on one
    assert all(max(Counter(radio[d] for d in drones).values()) == 2 for drones in hosted)
    crossing = _children("mission_files/crossing.yaml", workers_per_process=6)
    group = {r.name: r.group for r in load_mission("mission_files/crossing.yaml").drones}
    assert [{group[a] for a in crossing[w] if a.startswith("cf")} for w in ("w1", "w2")] == [{"red"}, {"blue"}]


def test_a_worker_phase_outside_the_period_is_refused_by_name():
    result = CliRunner().invoke(app, ["worker", "--mission", "mission_files/demo.yaml", "--phase", "1.5"])
    assert result.exit_code == 2 and "--phase" in result.output and "Traceback" not in result.output


def test_a_wall_clock_run_with_more_worker_processes_than_the_cores_turn_around_gets_advice():
    advice = realtime_advice(drones=15, processes=15, samples=1024, cores=2)
    assert advice is not None and "--workers-per-process 5 --samples 256" in advice
    assert "--samples" not in realtime_advice(drones=15, processes=15, samples=256, cores=2)
    assert realtime_advice(drones=15, processes=3, samples=256, cores=2) is None
    assert realtime_advice(drones=15, processes=15, samples=1024, cores=16) is None


def test_processes_joining_from_outside_hold_the_first_tick_and_bad_names_are_refused(capsys):
    sim = _children("mission_files/demo.yaml", wait_for=check_wait_for("observer, recorder"))["sim"]
    assert sim[sim.index("--wait-for") + 1] == "radio,tracker,sequencer,observer,recorder"
    with pytest.raises(SystemExit) as exit_:
        main(["launch", "mission_files/demo.yaml", "--wait-for", "ok,9lives"])
    err = capsys.readouterr().err
    assert exit_.value.code == 2 and "--wait-for" in err and "'9lives'" in err and "Traceback" not in err


def test_an_unknown_way_to_spawn_is_refused_by_name_before_anything_starts(capsys):
    with pytest.raises(SystemExit) as exit_:
        main(["launch", "mission_files/demo.yaml", "--spawn", "thread"])
    err = capsys.readouterr().err
    assert exit_.value.code == 2 and "--spawn" in err and "'thread'" in err and "Traceback" not in err


@pytest.mark.parametrize("argv", [
    ["launch", "mission_files/demo.yaml", "--samples", "2000000000"],  # every worker asked torch for 1.4 TB
    ["launch", "mission_files/demo.yaml", "--horizon", "100000"],
    ["launch", "mission_files/demo.yaml", "--spare-workers", "99999999999999999999"],  # OverflowError
    ["launch", "mission_files/demo.yaml", "--workers", "1000000"],
    ["worker", "--workers-per-process", "99999999999999999999999"],  # its announcement could not be encoded
])
def test_sizes_beyond_any_machine_are_refused_naming_the_option_before_anything_starts(argv, capsys):
    with pytest.raises(SystemExit) as exit_:
        main(argv)
    err = capsys.readouterr().err
    assert exit_.value.code == 2 and argv[-2] in err and "Traceback" not in err


def test_a_hub_endpoint_that_cannot_be_listened_on_is_refused_before_anything_starts(tmp_path, capsys):
    for endpoint, why in (("tcp/192.0.2.1:7447", "cannot listen on"), ("tcp/127.0.0.1:0", "expected tcp/HOST:PORT"),
                          ("udp/127.0.0.1:7447", "expected tcp/HOST:PORT"),
                          ("tcp/127.0.0.1:\u00b2", "expected an endpoint")):
        with pytest.raises(SystemExit) as exit_:
            main(["launch", "mission_files/demo.yaml", "--headless", "--listen", endpoint,
                  "--log-dir", str(tmp_path / "logs")])
        err = capsys.readouterr().err
        assert exit_.value.code == 2 and "--listen" in err and why in err and "Traceback" not in err
    assert not (tmp_path / "logs").exists()
    free = f"tcp/127.0.0.1:{free_tcp_port()}"
    assert check_hub_endpoint(free) == free


def test_the_launch_prints_the_events_an_operator_must_see_and_not_the_others():
    from rich.console import Console

    from groundstation.bus import keys
    from groundstation.bus.payloads import Event
    from groundstation.processes.launch import MissionProgress

    console = Console(record=True, width=200)
    progress = MissionProgress(load_mission("mission_files/demo.yaml"), console)
    with progress:
        for kind, message in (("tick_timeout", "tick 37 (t=3.70 s): no answer after 10.0 s from radio acks for cf3; "
                                               "going on"), ("kill", "cf2 killed (land, operator)"),
                              ("geofence", "cf4: setpoint 0.30 m outside the arena, held at its edge"),
                              ("worker_joined", "w1 joined"), ("link_error", "cf5: 2 link error(s) [/]"),
                              ("land", "cf6: no setpoint for 1.00 s: the radio manager lands it")):
            progress.on_event(keys.EVENTS, Event(kind=kind, stamp_s=3.7, source="sim", message=message))
        # free JSON from the bus, rendered in the progress bar: markup in it killed the progress thread
        progress.on_event(keys.EVENTS, Event(kind="phase_ended", stamp_s=4.0, source="sequencer", message="",
                                             data={"index": 0, "ended_by": "[/]", "coverage": "high"}))
        progress.progress.refresh()
    text = console.export_text()
    assert "link_error: cf5: 2 link error(s) [/]" in text and "land: cf6: no setpoint" in text
    assert "[/], coverage -" in text
    assert "tick_timeout: tick 37 (t=3.70 s): no answer after 10.0 s from radio acks for cf3; going on" in text
    assert "kill: cf2 killed" in text and "w1 joined" not in text
    assert "geofence: cf4: setpoint 0.30 m outside the arena, held at its edge" in text
