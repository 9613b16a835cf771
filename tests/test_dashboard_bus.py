"""The dashboard on a real zenoh loopback network: a synthetic run published, recorded, read back."""

from __future__ import annotations

import hashlib
import math
import os
import signal
import subprocess
import sys
import time
import warnings
from pathlib import Path

import numpy as np
import pytest

from dashboard_rrd import assert_dashboard_recording, assert_phases
from dashboard_synthetic import TEST_MISSION_YAML, publish, synthetic_run, wait_until_matched
from groundstation.bus import keys
from groundstation.bus.payloads import DroneStatus, MissionFile, StatusReport
from groundstation.bus.query import serve
from groundstation.bus.session import close_quietly, free_tcp_port, open_session
from groundstation.dashboard import BusOptions, Dashboard, read_rrd, scene
from groundstation.dashboard.recorder import SUBSCRIPTIONS
from groundstation.mission import load_mission_text

GS = str(Path(sys.executable).with_name("gs"))
ALL_KEYS = [keys.state("cf1"), keys.plan(keys.DEFAULT_GROUP, "cf1"), keys.setpoint("cf1"), keys.OBSTACLE_TRACKS,
            keys.MISSION_PATTERN, keys.MISSION_PHASE, keys.EVENTS, keys.RADIO_STATS]


@pytest.fixture
def hub():
    port = free_tcp_port()
    session = open_session(listen=[f"tcp/127.0.0.1:{port}"])
    yield session, port
    close_quietly(session)


@pytest.fixture(scope="module")
def mission():
    return load_mission_text(TEST_MISSION_YAML, source="dashtest.yaml")


@pytest.fixture(scope="module")
def run(mission):
    return synthetic_run(mission, ticks=20, phase_ticks=(0, 10), kill_tick=5, kill="cf2")


def test_synthetic_run_is_recorded_frame_by_frame(tmp_path, hub, mission, run):
    session, port = hub
    # the sequencer's mission/file queryable: the dashboard is given no mission and fetches it
    queryable = serve(session, keys.MISSION_FILE, None, lambda key, _: MissionFile(
        name=mission.name, path="dashtest.yaml", text=TEST_MISSION_YAML,
        sha256=hashlib.sha256(TEST_MISSION_YAML.encode()).hexdigest()))
    path = tmp_path / "run.rrd"
    notes: list[str] = []
    with Dashboard(BusOptions(connect=(f"tcp/127.0.0.1:{port}",)), record=path, say=notes.append) as dash:
        wait_until_matched(session, ALL_KEYS)
        session.put(keys.state("cf1"), b"{not a payload")  # dropped by the subscriber, counted, no crash
        publish(session, run.messages)
        states = sum(len(frame) for frame in run.states)
        assert dash.recorder.wait_for(lambda logged: logged.get("state", 0) == states and logged.get("phase", 0) == 2,
                                      timeout=30), dash.recorder.logged
        assert dash.recorder.malformed == 1
        assert dash.recorder.mission is not None and dash.recorder.mission.name == "dashtest"
    queryable.undeclare()
    assert any(str(path) in note and "rerun" in note for note in notes), notes

    rrd = read_rrd(path)
    assert_dashboard_recording(rrd, mission.drone_names, run.states, run.phase_starts)
    assert scene.STATIC_OBSTACLES in rrd.entity_paths  # from the fetched mission
    assert scene.obstacle_path("ball") in rrd.entity_paths and f"{scene.obstacle_path('ball')}/prediction" in rrd.entity_paths
    # cf2 was killed at 0.5 s: its colour turns to "killed" then, the kill is in the text log, the pattern shrinks
    # (events and states travel on different keys, whose relative order zenoh does not keep: states stamped
    # after the kill may be drawn before it arrives; the recolours logged then come last and win)
    colours = rrd.colours(scene.drone_path("cf2"))
    assert {c for t, c in colours if t < 0.5 - 1e-9} == {scene.STATE_COLOURS["flying"]}
    assert {c for t, c in colours if t >= 0.5 - 1e-9} == {scene.STATE_COLOURS["killed"]}
    kills = [(t, level, text) for t, _, level, text in rrd.texts(scene.LOG_EVENTS) if "[kill]" in text]
    assert kills == [(pytest.approx(0.5), "WARN", "[kill] cf2: cf2 killed by the operator; it lands (sequencer)")]
    alive = rrd.scalars(scene.AGENTS_ALIVE)
    assert {v for t, v in alive if t < 0.5} == {4.0} and {v for t, v in alive if t >= 0.5} == {3.0}
    coverage = [v for _, v in rrd.scalars(scene.formation_path(keys.DEFAULT_GROUP, "coverage"))]
    assert len(coverage) >= 15 and all(0.0 <= v <= 1.0 for v in coverage)
    assert [v for _, v in rrd.scalars(scene.DROPPED_FRAMES)][-1] == 0.0
    # the plan drawn at a tick is the trajectory published then
    published = next(p for k, p in run.messages if k == keys.plan(keys.DEFAULT_GROUP, "cf3") and p.cycle == 7)
    (drawn,) = [strips for t, strips in rrd.strips(scene.plan_path("cf3")) if abs(t - published.stamp_s) < 1e-6]
    assert np.allclose(drawn[0], published.trajectory, atol=1e-5)


@pytest.mark.e2e
def test_gs_dashboard_without_display_records_and_says_how_to_open(tmp_path, hub, mission, run):
    session, port = hub
    mission_file = tmp_path / "dashtest.yaml"
    mission_file.write_text(TEST_MISSION_YAML)
    env = {k: v for k, v in os.environ.items() if k not in ("DISPLAY", "WAYLAND_DISPLAY")}
    proc = subprocess.Popen([GS, "dashboard", "--mission", str(mission_file), "--connect", f"tcp/127.0.0.1:{port}"],
                            cwd=tmp_path, env=env, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
    try:
        wait_until_matched(session, [key for key in ALL_KEYS], timeout=30)
        publish(session, run.messages[:60])  # the first phase start and a few ticks
        recordings = []
        deadline = time.monotonic() + 20
        while not recordings and time.monotonic() < deadline:  # the file appears once the first chunk is written
            recordings = list((tmp_path / "results" / "dashboard").glob("dashtest-*.rrd"))
            time.sleep(0.1)  # polling a file for a condition, bounded by the deadline
        assert recordings, "no recording under results/dashboard/"
        # wait (bounded) until the streamed file holds the first phase: then SIGINT loses nothing that matters
        while time.monotonic() < deadline:
            try:
                with warnings.catch_warnings():
                    warnings.simplefilter("ignore")  # "no footer yet": the file is still being written
                    if read_rrd(recordings[0]).texts(scene.LOG_PHASE):
                        break
            except Exception:  # a chunk half written: read again
                pass
            time.sleep(0.1)
        proc.send_signal(signal.SIGINT)
        out, _ = proc.communicate(timeout=30)
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.communicate()
    assert proc.returncode == 0, out
    assert "no display" in out and f"rerun {Path('results/dashboard') / recordings[0].name}" in out, out
    rrd = read_rrd(recordings[0])  # complete after a clean detach
    assert_phases(rrd, run.phase_starts[:1])
    assert {scene.drone_path(d) for d in mission.drone_names} <= rrd.entity_paths


def test_attaching_mid_phase_draws_that_phase_from_the_status(tmp_path, hub, mission):
    session, port = hub
    # a sequencer in phase 2 ("square") with cf2 gone: it answers gs/cmd/status and holds its token
    report = StatusReport(mission=mission.name, phase="square", phase_index=1, stamp_s=7.5, coverage=0.8,
                          uniformity=0.9, pattern_score=1.0, drones=tuple(
                              DroneStatus(name=d, state="flying", position=[0, 0, 1], alive=d != "cf2",
                                          planner_hz=10.0, latency_ms=3.0, worker=f"w-{d}")
                              for d in mission.drone_names))
    queryable = serve(session, keys.CMD_STATUS, None, lambda key, _: report)
    token = session.liveliness().declare_token(keys.process_alive("sequencer"))
    path = tmp_path / "attach.rrd"
    with Dashboard(BusOptions(connect=(f"tcp/127.0.0.1:{port}",)), mission=mission, record=path,
                   say=lambda _: None) as dash:
        assert dash.recorder.wait_for(lambda logged: logged.get("sequencer_up", 0) == 1, timeout=20)
    token.undeclare()
    queryable.undeclare()
    rrd = read_rrd(path)
    assert [(t, text) for t, _, _, text in rrd.texts(scene.LOG_PHASE)] == [(7.5, 'attached during phase 2/2 "square"')]
    assert rrd.scalars(scene.AGENTS_ALIVE) == [(7.5, 3.0)]  # the square rebuilt for the 3 drones alive
    ((t, strips),) = rrd.strips(f"{scene.pattern_path(keys.DEFAULT_GROUP)}/boundary")
    corners = np.abs(np.concatenate(strips)[:, :2]).max(axis=0)
    side = math.sqrt(4 * mission.area_per_agent) * math.sqrt(3 / 4)  # sized for 4, scaled by sqrt(3/4)
    assert t == 7.5 and np.allclose(corners, side / 2, atol=0.03)


def test_every_key_the_dashboard_draws_is_subscribed():
    subscribed = {key for key, _, _ in SUBSCRIPTIONS}
    assert {keys.ALL_STATES, keys.ALL_PLANS, keys.ALL_SETPOINTS, keys.OBSTACLE_TRACKS, keys.MISSION_PATTERN,
            keys.MISSION_PHASE, keys.EVENTS, keys.RADIO_STATS, keys.STATUS} == subscribed
