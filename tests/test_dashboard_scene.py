"""The dashboard's pure parts: geometry, drone status, the frame queue, the blueprint, the recorder under
load (fed directly), the batch-trial logger, and the CLI's argument checks."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest
import rerun as rr
import torch

from dashboard_synthetic import TEST_MISSION_YAML
from groundstation.bus.payloads import (DroneState, Event, GroupPattern, ObstacleTrack, PatternUpdate, PhaseUpdate,
                                        Plan, Setpoint)
from groundstation.cli.dashboard_cmd import split_connect
from groundstation.dashboard import build_blueprint, log_batch_trial, read_rrd, scene
from groundstation.dashboard import geometry
from groundstation.dashboard.frame_queue import FrameQueue
from groundstation.dashboard.recorder import Recorder
from groundstation.dashboard.settings import DrawSettings
from groundstation.dashboard.swarm_state import SwarmState
from groundstation.dashboard.urls import check_viewer_url, web_viewer_url
from groundstation.dashboard.viewer import open_outputs
from groundstation.errors import InputError
from groundstation.mission import load_mission, load_mission_text
from groundstation.patterns import build_pattern
from groundstation.planner import PlannerConfig
from groundstation.prediction import CvUkf, TrackerConfig, TrackState
from groundstation.runtime.formation import region_at
from groundstation.runtime.worker_core import Predictor


@pytest.fixture(autouse=True)
def strict_rerun():
    rr.set_strict_mode(True)  # a bad archetype argument raises instead of being logged and dropped
    yield
    rr.set_strict_mode(False)


def _state(drone: str, t: float, z: float = 1.0, *, lost: bool = False, xy=(0.0, 0.0), v=(0.0, 0.0)) -> DroneState:
    return DroneState(drone=drone, stamp_s=t, frame_id=int(t * 120), position=[*xy, z], velocity=[*v, 0.0],
                      covariance=np.eye(6) * 1e-4, lost=lost)


def _group(desc="circle", *, agents=4, scale=1.0, centre=(0.0, 0.0), path=(), speed=0.0, start_s=0.0) -> GroupPattern:
    return GroupPattern(desc={"name": desc, "area": 2.0} if isinstance(desc, str) else desc, centre=list(centre),
                        scale=scale, agents=agents, reference_agents=4, path=[list(p) for p in path], speed=speed,
                        start_s=start_s)


# --- geometry -------------------------------------------------------------------------------------

def test_outline_lies_on_the_boundary_and_follows_scale_and_centre():
    group = _group("A", scale=0.8, centre=(1.0, 2.0))
    lines = geometry.placed_outline(group, 0.0)
    region = region_at(group, 0.0)
    points = torch.as_tensor(np.concatenate(lines), dtype=torch.float64)
    assert len(points) > 100
    step = max(np.subtract(region.bounds[2:], region.bounds[:2])) / geometry.OUTLINE_CELLS
    assert region.sdf(points).abs().max() < step  # on Phi = 0 to within one tracing cell


def test_ellipse_has_the_covariance_axes_grown_by_the_radius():
    cov = np.array([[0.04, 0.0], [0.0, 0.01]])
    ring = geometry.ellipse(np.array([1.0, 1.0]), cov, sigmas=2.0, pad=0.3)
    offsets = ring - [1.0, 1.0]
    assert np.isclose(np.abs(offsets[:, 0]).max(), 0.3 + 2 * 0.2) and np.isclose(np.abs(offsets[:, 1]).max(), 0.3 + 2 * 0.1)
    assert np.allclose(ring[0], ring[-1])  # closed


def test_obstacle_prediction_is_the_planners_ukf_prediction():
    track = ObstacleTrack(id="b", position=[1, 2], velocity=[0.5, -0.2], covariance=np.diag([0.01, 0.02, 0.1, 0.05]),
                          radius=0.3)
    means, covs = geometry.predict_tracks((track,), 15, 0.1)
    ukf = CvUkf(TrackerConfig(dt=0.1))
    x = torch.tensor([[1.0, 2.0, 0.5, -0.2]], dtype=torch.float64)
    mu, cu = ukf.predict_horizon(TrackState(x, torch.tensor(track.covariance)[None]), 15, 0.1)
    assert np.allclose(means, mu.numpy(), atol=1e-9) and np.allclose(covs, cu.numpy(), atol=1e-9)


def _links(states, groups, plans=None, max_neighbours: int = 8, share_plans=None) -> list[tuple[int, int]]:
    cfg = PlannerConfig.from_mapping({"sensing_radius": 1.5, "max_neighbours": max_neighbours})
    return geometry.neighbour_pairs(states, groups, plans or [None] * len(states), 1.0,
                                    Predictor(cfg, torch.device("cpu"), torch.float64), share_plans or {})


def test_neighbour_links_join_the_nearest_of_one_group_within_the_sensing_radius():
    states = [_state(f"cf{i}", 1.0, xy=(x, 0.0)) for i, x in enumerate((0.0, 1.0, 2.0, 10.0))]
    assert _links(states, ["a"] * 4) == [(0, 1), (1, 2)]
    # one neighbour each: 0-1, 1-0 or 1-2 (a tie), 2-1
    assert _links(states, ["a"] * 4, max_neighbours=1) == [(0, 1), (1, 2)]
    # groups do not see each other (crossing.yaml): the drone of group b, 1 m from two of a, is linked to none
    assert _links(states, ["a", "b", "a", "a"]) == []


# cf2, 1.4 m off, heads through cf0; cf1, 1.0 m off, hovers; cf3 hovers beside cf2, its nearest. With room for one
# neighbour, cf0 plans against cf2 when the workers see cf2 coming (its plan, or its motion-capture velocity).
CROSSING_CF2 = [("cf0", (0.0, 0.0)), ("cf1", (0.0, 1.0)), ("cf2", (1.4, 0.0)), ("cf3", (1.4, 0.5))]


def _heading_plan(stamp_s: float) -> Plan:
    cfg = PlannerConfig()
    xy = np.array([1.4, 0.0]) + np.arange(cfg.horizon + 1)[:, None] * cfg.dt * np.array([-1.0, 0.0])
    return Plan(drone="cf2", group="a", worker="w1", cycle=0, tick=0, stamp_s=stamp_s, dt_s=cfg.dt,
                trajectory=np.c_[xy, np.ones(len(xy))], covariance=np.tile(np.eye(3) * 1e-4, (len(xy), 1, 1)),
                planner_hz=10.0)


def test_neighbour_links_are_the_workers_neighbours_whose_predicted_paths_come_closest():
    hovering = [_state(d, 1.0, xy=xy) for d, xy in CROSSING_CF2]
    plans = [None, None, _heading_plan(1.0), None]
    assert _links(hovering, ["a"] * 4, max_neighbours=1) == [(0, 1), (2, 3)]  # no plans: the nearest now
    assert _links(hovering, ["a"] * 4, plans, max_neighbours=1) == [(0, 1), (0, 2), (2, 3)]
    # a group that does not share plans is seen through motion capture (share_plans: false), here hovering
    assert _links(hovering, ["a"] * 4, plans, max_neighbours=1, share_plans={"a": False}) == [(0, 1), (2, 3)]
    moving = [_state(d, 1.0, xy=xy, v=(-1.0, 0.0) if d == "cf2" else (0.0, 0.0)) for d, xy in CROSSING_CF2]
    assert _links(moving, ["a"] * 4, max_neighbours=1) == [(0, 1), (0, 2), (2, 3)]


def test_the_links_of_a_frame_read_the_plans_shared_before_it():
    swarm = SwarmState()
    for stamp in (0.9, 1.0, 1.1):
        swarm.apply_plan(dataclasses.replace(_heading_plan(stamp), cycle=round(stamp * 10)))
    record = swarm.drone("cf2")
    assert record.plan_before(1.0).stamp_s == 0.9 and record.plan_before(1.25).stamp_s == 1.1
    assert record.plan_before(0.9) is None


def test_the_recorder_links_drones_of_one_group_only(tmp_path):
    rec = rr.RecordingStream("groundstation", make_default=False, make_thread_default=False)
    rec.save(tmp_path / "links.rrd")
    recorder = Recorder(rec, mission=load_mission("mission_files/crossing.yaml"))  # cf1, cf2 red; cf7 blue
    for k in range(5):
        for drone, xy in (("cf1", (0.0, 0.0)), ("cf2", (1.0, 0.0)), ("cf7", (0.0, 0.5))):
            recorder.enqueue("state", _state(drone, 0.1 * k, xy=xy))
    recorder.start()
    recorder.stop()
    rec.disconnect()
    links = read_rrd(tmp_path / "links.rrd").strips(scene.LINKS)
    assert len(links) == 5 and not recorder.errors
    assert all([s[:, :2].round(6).tolist() for s in strips] == [[[0.0, 0.0], [1.0, 0.0]]] for _, strips in links)


def test_unoccupied_cells_are_inside_and_far_from_every_drone():
    region = build_pattern({"name": "square", "size": 2.0})
    occupants = np.array([[0.0, 0.0], [0.6, 0.6]])
    cells = geometry.unoccupied_cells(region, occupants, r_occupy=0.5, spacing=0.1)
    assert len(cells) > 0
    assert (region.sdf(torch.as_tensor(cells)) < 0).all()
    assert np.linalg.norm(cells[:, None] - occupants[None], axis=-1).min() > 0.5
    every = geometry.unoccupied_cells(region, np.zeros((0, 2)), r_occupy=0.5, spacing=0.1)
    far = np.linalg.norm(every[:, None] - occupants[None], axis=-1).min(axis=1) > 0.5
    assert len(cells) == far.sum()  # exactly the inside cells that are far from both


# --- drone status -------------------------------------------------------------------------------

def test_status_follows_height_tracking_and_the_events_from_their_stamp():
    swarm = SwarmState(load_mission_text(TEST_MISSION_YAML))
    assert swarm.drones["cf1"].status() == "landed"  # nothing heard yet
    swarm.apply_state(_state("cf1", 0.0, z=0.0))
    swarm.apply_state(_state("cf1", 0.1, z=1.0))
    swarm.apply_state(_state("cf2", 0.1, lost=True))
    assert swarm.drones["cf1"].status(t_s=0.0) == "landed" and swarm.drones["cf1"].status() == "flying"
    assert swarm.drones["cf2"].status() == "lost"
    swarm.apply_event(Event(kind="kill", stamp_s=0.1, source="t", message="", drone="cf1"))
    assert swarm.drones["cf1"].status(t_s=0.05) == "landed" and swarm.drones["cf1"].status(t_s=0.1) == "killed"
    swarm.apply_event(Event(kind="crash", stamp_s=0.2, source="t", message="", drone="cf1"))
    assert swarm.drones["cf1"].status() == "crashed"  # the worst applies
    swarm.apply_event(Event(kind="drone_lost", stamp_s=0.1, source="t", message="", drone="cf3"))
    assert swarm.status_counts() == {"flying": 0, "landed": 1, "lost": 2, "crashed": 1, "killed": 0}
    assert [r.name for r in swarm.flying(t_s=0.1)] == []


# --- frame queue --------------------------------------------------------------------------------

def test_a_full_queue_drops_the_oldest_frames_but_keeps_events():
    queue = FrameQueue(capacity=4)
    assert queue.put("phase", droppable=False)
    for i in range(5):
        queue.put(f"state{i}")
    assert not queue.put("event", droppable=False)  # room made by dropping state2, the oldest frame left
    assert queue.dropped == 3 and queue.drain(timeout=0) == ["phase", "state3", "state4", "event"]
    queue = FrameQueue(capacity=3)
    for item in ("e1", "e2", "e3"):
        queue.put(item, droppable=False)
    assert not queue.put("e4", droppable=False)  # full of must-keep items: the newest goes, counted
    assert queue.drain(timeout=0) == ["e1", "e2", "e3"] and queue.dropped == 1


def test_queue_order_and_counts_exactly():
    queue = FrameQueue(capacity=4)
    queue.put("phase", droppable=False)
    for i in range(5):
        queue.put(f"state{i}")
    assert queue.dropped == 2 and queue.drain(timeout=0, limit=3) == ["phase", "state2", "state3"]
    assert queue.drain(timeout=0) == ["state4"] and queue.drain(timeout=0) == [] and len(queue) == 0
    queue.put("state5")
    queue.put("event", droppable=False)
    assert queue.discard_droppable() == 1 and queue.drain(timeout=0) == ["event"] and queue.dropped == 3


# --- recorder ------------------------------------------------------------------------------------

def test_recorder_under_load_drops_frames_and_says_so(tmp_path):
    mission = load_mission_text(TEST_MISSION_YAML)
    rec = rr.RecordingStream("groundstation", make_default=False, make_thread_default=False)
    path = tmp_path / "load.rrd"
    rec.save(path)
    recorder = Recorder(rec, mission=mission, capacity=10)
    # queued before the logging thread runs: 30 states into room for 10, and a kill that must survive
    for k in range(30):
        recorder.enqueue("state", _state("cf1", 0.1 * k, xy=(0.01 * k, 0.0)))
    recorder.enqueue("event", Event(kind="kill", stamp_s=2.9, source="t", message="operator", drone="cf1"))
    recorder.start()
    recorder.stop()
    rec.disconnect()
    assert recorder.queue.dropped == 21 and recorder.logged == {"state": 9, "event": 1}
    rrd = read_rrd(path)
    assert [round(t, 6) for t, _ in rrd.points(scene.drone_path("cf1"))] == [round(0.1 * k, 6) for k in range(21, 30)]
    warnings = [(level, text) for _, _, level, text in rrd.texts(scene.LOG_DASHBOARD)]
    assert warnings == [("WARN", "dashboard is behind: dropped 21 frames (total 21); the mission is not affected")]
    assert rrd.scalars(scene.DROPPED_FRAMES)[-1][1] == 21.0
    assert any("[kill] cf1" in text for _, _, _, text in rrd.texts(scene.LOG_EVENTS))


def test_a_wall_clock_run_is_recorded_on_the_sims_clock(tmp_path):
    """Wall-clock mode: states on the sim's clock, the sequencer's and the workers' payloads on Unix time.
    Everything lands on one sim_time timeline, so the pattern is in force at the states' frames."""
    mission = load_mission_text(TEST_MISSION_YAML)
    rec = rr.RecordingStream("groundstation", make_default=False, make_thread_default=False)
    path = tmp_path / "wall.rrd"
    rec.save(path)
    unix = [1.8e9 + 40.0]
    recorder = Recorder(rec, mission=mission, unix=lambda: unix[0])  # the sim's clock read 0 at Unix 1.8e9 + 40
    start = 1.8e9 + 40.5  # the sequencer starts the phase 0.5 s after the sim's zero
    recorder.enqueue("pattern", PatternUpdate(phase_index=0, phase_name="P", stamp_s=start,
                                              groups={"default": _group(start_s=start)}))
    recorder.enqueue("phase", PhaseUpdate(index=0, name="P", phases=1, started_s=start, trigger="converged"))
    for k in range(20):
        unix[0] = 1.8e9 + 40.0 + 0.1 * k
        recorder.enqueue("state", _state("cf1", 0.1 * k, xy=(0.3, 0.0)))
        recorder.enqueue("setpoint", Setpoint(drone="cf1", cycle=k, tick=None, stamp_s=unix[0], frame_id=12 * k,
                                              frame_stamp_s=0.1 * k, position=[0.3, 0, 1], velocity=[0, 0, 0],
                                              acceleration=[0, 0, 0], yaw=0.0, planning_ms=9.0,
                                              planning_cpu_ms=4.5))
    recorder.start()
    recorder.stop()
    rec.disconnect()
    assert not recorder.errors
    rrd = read_rrd(path)
    phase_texts = rrd.texts(scene.LOG_PHASE)
    assert len(phase_texts) == 1 and phase_texts[0][0] == pytest.approx(0.5)
    coverage = rrd.scalars(scene.formation_path("default", "coverage"))
    assert coverage and coverage[0][0] >= 0.5 - 1e-6 and coverage[-1][0] <= 1.9 + 1e-6  # the pattern from 0.5 s
    planning = rrd.scalars(scene.planning_time_path("cf1"))
    assert [v for _, v in planning] == [9.0] * 20
    assert [round(t, 6) for t, _ in planning] == [round(0.1 * k, 6) for k in range(20)]
    assert [v for _, v in rrd.scalars(scene.planning_time_path("cf1", "planning_cpu_ms"))] == [4.5] * 20


def test_a_pattern_that_cannot_be_drawn_is_reported_not_fatal(tmp_path):
    rec = rr.RecordingStream("groundstation", make_default=False, make_thread_default=False)
    rec.save(tmp_path / "bad.rrd")
    recorder = Recorder(rec)
    bad = PatternUpdate(phase_index=0, phase_name="x", stamp_s=0.0,
                        groups={"default": _group({"name": "no-such-shape", "area": 1.0})})
    recorder.enqueue("pattern", bad)
    recorder.enqueue("state", _state("cf1", 0.0))
    recorder.start()
    recorder.stop()
    rec.disconnect()
    assert recorder.errors == {"pattern": 1} and recorder.logged == {"state": 1}
    texts = [text for _, _, _, text in read_rrd(tmp_path / "bad.rrd").texts(scene.LOG_DASHBOARD)]
    assert texts == ["cannot draw a pattern; see the dashboard's log"]


# --- blueprint, text, outputs ------------------------------------------------------------------------

def test_blueprint_frames_the_arena_and_builds_in_strict_mode(tmp_path):
    mission = load_mission_text(TEST_MISSION_YAML)
    rec = rr.RecordingStream("groundstation", make_default=False, make_thread_default=False)
    rec.save(tmp_path / "bp.rrd", default_blueprint=build_blueprint(DrawSettings.from_mission(mission)))
    rec.disconnect()
    assert read_rrd(tmp_path / "bp.rrd").has_blueprint
    assert DrawSettings.from_mission(mission).arena == (-2.0, -2.0, 2.0, 2.0)


def test_the_unoccupied_cells_follow_a_phase_s_own_attraction_grid():
    square = "  - {name: square, pattern: square, trigger: {type: timeout, after_s: 1.0}"
    text = TEST_MISSION_YAML.replace(square + "}\n",
                                     square + ",\n     planner: {attraction: {r_occupy: 0.4, grid_spacing: 0.05}}}\n")
    assert text != TEST_MISSION_YAML
    settings = DrawSettings.from_mission(load_mission_text(text))
    mission_cells = (settings.r_occupy, settings.grid_spacing)
    assert settings.cells_of(0) == mission_cells and settings.cells_of(1) == (0.4, 0.05)
    assert settings.cells_of(7) == mission_cells  # a phase the mission does not have: the mission's own


def test_event_levels_and_texts():
    crash = scene.event_text(Event(kind="crash", stamp_s=1.0, source="sim", message="hit the pillar", drone="cf3"))
    assert crash.text.as_arrow_array().to_pylist() == ["[crash] cf3: hit the pillar (sim)"]
    assert crash.level.as_arrow_array().to_pylist() == ["ERROR"]
    done = scene.event_text(Event(kind="mission_completed", stamp_s=9.0, source="sequencer", message="done"))
    assert done.level.as_arrow_array().to_pylist() == ["INFO"]
    late = scene.event_text(Event(kind="tick_timeout", stamp_s=3.7, source="sim", message="tick 37: going on"))
    assert late.level.as_arrow_array().to_pylist() == ["WARN"]  # the run no longer repeats itself
    fenced = scene.event_text(Event(kind="geofence", stamp_s=4.0, source="radio", drone="cf2",
                                    message="cf2: setpoint 0.30 m outside the arena, held at its edge"))
    assert fenced.level.as_arrow_array().to_pylist() == ["WARN"]  # a planner sent a drone at a wall


def test_with_no_display_and_no_output_it_records_to_a_named_file(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    monkeypatch.delenv("DISPLAY", raising=False)
    monkeypatch.delenv("WAYLAND_DISPLAY", raising=False)
    said: list[str] = []
    rec = rr.RecordingStream("groundstation", make_default=False, make_thread_default=False)
    outputs = open_outputs(rec, build_blueprint(), name="aero", say=said.append)
    rec.disconnect()
    assert outputs.recording is not None and outputs.recording.parent.as_posix() == "results/dashboard"
    assert outputs.recording.name.startswith("aero-") and outputs.recording.suffix == ".rrd"
    assert said[0].startswith("no display") and f"rerun {outputs.recording}" in said[1]


def test_connect_values_split_into_bus_endpoints_and_one_viewer():
    assert split_connect(["tcp/127.0.0.1:7447", "rerun+http://127.0.0.1:9876/proxy"]) == (
        ("tcp/127.0.0.1:7447",), "rerun+http://127.0.0.1:9876/proxy")
    with pytest.raises(InputError, match="--connect"):
        split_connect(["http://127.0.0.1:9090"])
    with pytest.raises(InputError, match="at most one viewer"):
        split_connect(["rerun://a:1/proxy", "rerun://b:2/proxy"])
    with pytest.raises(InputError, match="rerun viewer URL"):
        check_viewer_url("rerun+http://127.0.0.1:9876/")
    assert web_viewer_url(9090, 9876) == "http://127.0.0.1:9090/?url=rerun%2Bhttp%3A%2F%2F127.0.0.1%3A9876%2Fproxy"


# --- batch trials -------------------------------------------------------------------------------

def test_batch_trial_is_logged_with_the_dashboard_layout(tmp_path):
    steps, agents, dt = 6, 3, 0.1
    positions = torch.stack([torch.tensor([[math.cos(a + 0.1 * k), math.sin(a + 0.1 * k)] for a in (0, 2, 4)])
                             for k in range(steps)])
    alive = torch.ones(steps, agents, dtype=torch.bool)
    alive[4:, 1] = False
    coverage = torch.linspace(0.1, 0.6, steps - 1)  # one fewer than positions: aligned to the last steps
    path = log_batch_trial(tmp_path / "trial.rrd", positions, alive, build_pattern({"name": "circle", "area": 3.0}),
                           dt, metrics={"coverage": coverage, "collisions": torch.zeros(steps)}, names=["x", "y", "z"])
    rrd = read_rrd(path)
    rows = rrd.points(scene.drone_path("y"))
    assert len(rows) == steps and np.allclose(rows[3][1][0, :2], positions[3, 1].numpy(), atol=1e-6)
    assert [c for _, c in rrd.colours(scene.drone_path("y"))][3:] == [scene.STATE_COLOURS["flying"]] + \
        [scene.STATE_COLOURS["killed"]] * 2
    logged = rrd.scalars(scene.formation_path("default", "coverage"))
    assert [round(t, 6) for t, _ in logged] == [round(dt * k, 6) for k in range(1, steps)]
    assert np.allclose([v for _, v in logged], coverage.numpy())
    assert "telemetry/batch/collisions" in rrd.entity_paths and rrd.has_blueprint
    assert [v for _, v in rrd.scalars(scene.AGENTS_ALIVE)] == [3, 3, 3, 3, 2, 2]
    with pytest.raises(ValueError, match="alive"):
        log_batch_trial(tmp_path / "bad.rrd", positions, alive[:, :2], build_pattern("circle", agents=3), dt)
