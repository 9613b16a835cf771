"""`gs launch MISSION --headless --record run.rrd`: the dashboard process records a real mission (real processes,
zenoh on loopback, lockstep). The recording, read back with rerun's own reader, holds every drone's entity, one
frame per state the tracker published, at the tracker's positions, and the mission's phase changes."""

from __future__ import annotations

import pytest

from dashboard_rrd import assert_entities, assert_frames_per_drone, assert_phases, assert_position_at
from e2e_support import Launched
from groundstation.bus import keys
from groundstation.bus.payloads import DroneState, Event, PhaseUpdate
from groundstation.bus.subscriber import subscribe
from groundstation.cli.main import main
from groundstation.dashboard import read_rrd
from groundstation.mission import load_mission
from groundstation.processes.launch import LaunchOptions, Launcher

MISSION = "tests/data/e2e/two_phase.yaml"


def _argv(options: LaunchOptions) -> dict[str, list[str]]:
    launcher = Launcher(load_mission(options.mission), options)
    launcher.plan_children()
    return {child.name: child.argv for child in launcher.children}


def test_headless_starts_a_dashboard_only_to_record_and_the_sim_waits_for_it():
    recording = _argv(LaunchOptions(mission=MISSION, headless=True, record="out/run.rrd"))
    assert recording["dashboard"][-2:] == ["--record", "out/run.rrd"]
    sim = recording["sim"]
    assert sim[sim.index("--wait-for") + 1] == "radio,tracker,sequencer,dashboard"

    bare = _argv(LaunchOptions(mission=MISSION, headless=True))
    assert "dashboard" not in bare and "--wait-for" not in bare["sim"]  # the sim's default: no dashboard


def test_with_no_display_the_launcher_names_the_recording_itself(monkeypatch):
    """So that `gs launch` can say where the mission went (the dashboard's own message is in its log)."""
    monkeypatch.delenv("WAYLAND_DISPLAY", raising=False)
    monkeypatch.delenv("DISPLAY", raising=False)
    launcher = Launcher(load_mission(MISSION), LaunchOptions(mission=MISSION))
    launcher.plan_children()
    argv = next(c.argv for c in launcher.children if c.name == "dashboard")
    assert launcher.recording is not None and launcher.recording.parent.as_posix() == "results/dashboard"
    assert launcher.recording.name.startswith(load_mission(MISSION).name + "-") and launcher.recording.suffix == ".rrd"
    assert argv[-2:] == ["--record", str(launcher.recording)]

    monkeypatch.setenv("DISPLAY", ":0")  # a display: the dashboard opens a viewer window, no file
    launcher = Launcher(load_mission(MISSION), LaunchOptions(mission=MISSION))
    launcher.plan_children()
    assert launcher.recording is None
    assert "--record" not in next(c.argv for c in launcher.children if c.name == "dashboard")


def test_a_recording_that_cannot_be_written_is_refused_before_anything_starts(tmp_path, capsys):
    blocker = tmp_path / "notes.txt"
    blocker.write_text("a file, not a folder\n")
    for bad in (blocker / "run.rrd", tmp_path):  # a folder that cannot be made; a folder, not a file
        with pytest.raises(SystemExit) as exit_:
            main(["launch", MISSION, "--headless", "--record", str(bad), "--log-dir", str(tmp_path / "logs")])
        err = capsys.readouterr().err
        assert exit_.value.code == 2 and "--record" in err and "cannot write" in err and "Traceback" not in err
        with pytest.raises(SystemExit) as exit_:
            main(["dashboard", "--mission", MISSION, "--record", str(bad)])
        assert exit_.value.code == 2 and "cannot write" in capsys.readouterr().err
    assert not (tmp_path / "logs").exists()  # no process was started
    assert blocker.read_text() == "a file, not a folder\n"


@pytest.mark.e2e
@pytest.mark.slow
def test_a_headless_launch_records_the_tracker_states_and_the_phase_changes(tmp_path):
    drones = load_mission(MISSION).drone_names
    rrd_path = tmp_path / "run.rrd"
    states: list[DroneState] = []
    phases: list[PhaseUpdate] = []
    ends: list[Event] = []
    with Launched(MISSION, tmp_path, "--record", str(rrd_path), "--workers-per-process", "3", hold=True) as run:
        subs = [subscribe(run.session, keys.ALL_STATES, DroneState, lambda _k, s: states.append(s)),
                subscribe(run.session, keys.MISSION_PHASE, PhaseUpdate, lambda _k, p: phases.append(p)),
                subscribe(run.session, keys.EVENTS, Event,
                          lambda _k, e: e.kind == "mission_completed" and ends.append(e))]
        run.release()  # the sim's first tick waits for this (and the dashboard's) token
        rc, output, summary = run.finish()
        for sub in subs:
            sub.undeclare()
    assert rc == 0, output + run.logs()
    assert summary["completed"] and len(ends) == 1, output
    assert [(p.index, p.name) for p in phases] == [(0, "circle"), (1, "square")]
    assert [p.name for p in phases] == [p["name"] for p in summary["phases"]]

    rrd = read_rrd(rrd_path)
    assert_entities(rrd, drones)
    # the tracker goes on until the launcher stops it, after the dashboard: compare up to the mission's end
    end_s = ends[0].stamp_s
    flown = [s for s in states if s.stamp_s <= end_s]
    assert {s.drone for s in flown} == set(drones)
    assert min(s.stamp_s for s in flown) < phases[0].started_s  # the recording starts before the first phase
    assert_frames_per_drone(rrd, flown, until_s=end_s)
    for state in flown:
        assert_position_at(rrd, state)
    assert_phases(rrd, [(p.started_s, p.name) for p in phases])
