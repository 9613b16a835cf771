"""The tracker's pure core: the drone Kalman filter on synthetic mocap, loss after 0.25 s, obstacle tracks, groups."""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest

from drivers.mocap_frame import MocapFrame, RigidBody
from groundstation.bus import keys
from groundstation.errors import InputError
from groundstation.mission import load_mission
from groundstation.processes.tracker import tracking_config
from groundstation.tracking import RoomCatalog
from groundstation.tracking.drone_estimator import DroneEstimator, EstimatorConfig
from groundstation.tracking.tracker import Tracker, TrackingConfig

RATE = 120.0
NOISE = 0.001
MISSIONS = "mission_files"


def _fixes(v, p0, frames, seed=0):
    rng = np.random.default_rng(seed)
    t = np.arange(frames) / RATE
    truth = np.asarray(p0) + t[:, None] * np.asarray(v)
    return t, truth, truth + rng.normal(0.0, NOISE, truth.shape)


def test_constant_velocity_estimate_has_the_right_velocity_and_a_consistent_covariance():
    v = np.array([0.6, -0.4, 0.15])
    errors, sigmas = [], []
    for seed in range(5):
        t, truth, z = _fixes(v, (0.3, -1.0, 0.5), 360, seed)
        est = DroneEstimator("cf1", (0.0, 0.0, 0.0), EstimatorConfig(measurement_std=NOISE))
        for ti, zi in zip(t, z):
            est.step(ti, zi)
        errors.append(np.concatenate([est.position - truth[-1], est.velocity - v]))
        sigmas.append(np.sqrt(np.diag(est.covariance)))
        assert not est.lost and est.fixes == 360
        assert np.allclose(est.covariance, est.covariance.T)
        assert np.all(np.linalg.eigvalsh(est.covariance) > 0)
    errors, sigmas = np.abs(np.array(errors)), np.array(sigmas)
    assert np.all(errors[:, 3:] < 0.1), errors              # m/s, from 1 mm noise at 120 Hz over 3 s
    assert np.all(errors[:, :3] < 3 * NOISE), errors
    assert np.all(sigmas[:, :3] < NOISE) and np.all(sigmas[:, 3:] < 0.1)  # it has converged below the raw noise
    assert np.all(errors < 4 * sigmas)                        # and its covariance does not claim too much
    assert np.mean(errors < 2 * sigmas) > 0.8


def test_a_drone_without_poses_is_lost_after_0_25_s_of_mocap_time_and_predicted_on():
    v = np.array([0.5, 0.0, 0.0])
    t, _, z = _fixes(v, (0.0, 0.0, 1.0), 240)
    est = DroneEstimator("cf1", (0.0, 0.0, 1.0))
    lost_at, var_before = None, None
    for k, (ti, zi) in enumerate(zip(t, z)):
        seen = k < 120  # poses stop after t = 119/120 s
        est.step(ti, zi if seen else None)
        if k == 119:
            var_before = est.covariance[0, 0]
        if est.lost and lost_at is None:
            lost_at = ti
    assert lost_at == pytest.approx(119 / RATE + 0.25)  # the first frame 0.25 s after the last pose
    assert est.covariance[0, 0] > 50 * var_before      # predicted on: the uncertainty grows
    assert est.position[0] == pytest.approx(0.5 * t[-1], abs=0.05)  # ... along its last velocity
    est.step(t[-1] + 1 / RATE, z[-1])
    assert not est.lost


def test_filters_stepping_over_the_same_interval_share_one_model_and_keep_filterpys_numbers():
    from filterpy.common import Q_discrete_white_noise

    a, b = DroneEstimator("cf1", (0.0, 0.0, 1.0)), DroneEstimator("cf2", (1.0, 0.0, 1.0))
    for est in (a, b):
        est.step(0.0, (0.0, 0.0, 1.0))
        est.step(2 / RATE, (0.01, 0.0, 1.0))  # a frame left out: the interval is two frames
    assert a.kf.Q is b.kf.Q and a.kf.F is b.kf.F  # built once for both
    dt = 2 / RATE
    assert np.allclose(a.kf.Q, Q_discrete_white_noise(dim=2, dt=dt, var=3.0**2, block_size=3, order_by_dim=False))
    assert np.allclose(a.kf.F[:3, 3:], np.eye(3) * dt) and not a.kf.Q.flags.writeable


def test_estimator_settings_are_checked():
    with pytest.raises(InputError, match="tracker.loss_timeout_s: expected a positive number"):
        EstimatorConfig(loss_timeout_s=0)


def _frame(k, bodies):
    return MocapFrame(k, k / RATE, tuple(RigidBody(n, None if p is None else tuple(p), None if p is None
                                                   else (0.0, 0.0, 0.0, 1.0)) for n, p in bodies.items()))


def _demo_tracker(**config):
    mission = load_mission(f"{MISSIONS}/demo.yaml")
    return mission, Tracker(RoomCatalog.from_mission(mission), TrackingConfig(**config))


def test_states_every_frame_and_loss_events_once():
    mission, tracker = _demo_tracker()
    start = {d.name: d.initial_position for d in mission.drones}
    outs = []
    for k in range(60):
        bodies = dict(start)
        if k >= 10:
            bodies["cf3"] = None  # occluded from frame 10 on
        outs.append(tracker.on_frame(_frame(k, bodies)))
    assert all(len(o.states) == 6 for o in outs)                       # state_hz None: every frame
    assert [o.states[0].stamp_s for o in outs[:3]] == [0.0, 1 / RATE, 2 / RATE]
    lost = [(k, e) for k, o in enumerate(outs) for e in o.events]
    assert [(k, e.kind, e.drone) for k, e in lost] == [(39, "tracking_lost", "cf3")]  # 9/120 + 0.25 s = frame 39
    cf3 = [s for s in outs[59].states if s.drone == "cf3"][0]
    assert cf3.lost and cf3.frame_id == 59 and cf3.stamp_s == pytest.approx(59 / RATE)  # predicted to the frame
    back = tracker.on_frame(_frame(60, start))
    assert [(e.kind, e.drone) for e in back.events] == [("tracking_regained", "cf3")]


def test_lockstep_publishes_once_per_tick_at_the_frame_of_t_k_even_when_the_tick_comes_first():
    mission, tracker = _demo_tracker(state_hz=0.0)
    start = {d.name: d.initial_position for d in mission.drones}
    assert not tracker.on_frame(_frame(0, start)).states  # ticks only
    out = tracker.on_tick(0.0)
    assert len(out.states) == 6 and {s.stamp_s for s in out.states} == {0.0}
    assert set(out.tracks) == {keys.OBSTACLE_TRACKS, keys.group_obstacle_tracks("default")}
    for k in range(1, 12):
        assert not tracker.on_frame(_frame(k, start))
    assert not tracker.on_tick(0.1).states  # frame 12 (t = 0.1 s) has not arrived yet
    out = tracker.on_frame(_frame(12, start))
    assert len(out.states) == 6 and {s.frame_id for s in out.states} == {12}
    assert not tracker.on_tick(0.1).states  # already published for this frame: not twice


def test_decimated_states():
    mission, tracker = _demo_tracker(state_hz=30.0)
    start = {d.name: d.initial_position for d in mission.drones}
    published = [k for k in range(24) if tracker.on_frame(_frame(k, start)).states]
    assert published == [0, 4, 8, 12, 16, 20]


def test_every_publication_carries_the_snapshot_of_every_drone_at_that_frame():
    mission, tracker = _demo_tracker(state_hz=30.0)
    start = {d.name: d.initial_position for d in mission.drones}
    first = tracker.on_frame(_frame(0, start))
    assert [s.drone for s in first.snapshot.states] == [d.name for d in mission.drones]
    assert list(first.snapshot.states) == first.states and first.snapshot.frame_id == 0
    assert tracker.on_frame(_frame(1, start)).snapshot is None  # nothing published: no snapshot either
    hidden = dict(start, cf3=None)
    loss = next(out for out in (tracker.on_frame(_frame(k, hidden)) for k in range(2, 60)) if out.events)
    # a loss publishes only the drone that changed; the snapshot still holds all six, at that frame
    assert [s.drone for s in loss.states] == ["cf3"] and len(loss.snapshot.states) == 6
    assert {s.frame_id for s in loss.snapshot.states} == {loss.snapshot.frame_id}
    assert [s.lost for s in loss.snapshot.states] == [d.name == "cf3" for d in mission.drones]


def test_a_long_occlusion_is_predicted_for_max_coast_s_then_held():
    """900 s unseen took the covariance past what a DroneState may carry; the estimate now stops moving after 10 s."""
    est = DroneEstimator("cf1", (0.0, 0.0, 1.0))
    est.step(0.0, (0.0, 0.0, 1.0))
    est.step(10.0, None)
    held = est.covariance.copy()
    est.step(900.0, None)
    assert est.lost and np.array_equal(est.covariance, held) and held.max() < 1e6
    est.step(900.0 + 1 / RATE, (1.0, 0.0, 1.0))  # seen again: the fix takes over at once
    assert not est.lost and est.position[0] == pytest.approx(1.0, abs=0.01)


def test_an_obstacle_seen_again_after_its_timeout_starts_a_new_track():
    """Frames that stop for long (1e9 s) made the UKF predict over the gap until its covariance broke."""
    mission = load_mission(f"{MISSIONS}/gate.yaml")
    tracker = Tracker(RoomCatalog.from_mission(mission))
    drones = {d.name: d.initial_position for d in mission.drones}
    for k in range(120):
        tracker.on_frame(_frame(k, {**drones, "entry": (-2.0, -1.0 + 0.5 * k / RATE, 1.0)}))
    out = tracker.on_frame(replace(_frame(120, {**drones, "entry": (1.0, 1.0, 1.0)}), timestamp=1e9))
    entry = next(t for t in out.tracks[keys.OBSTACLE_TRACKS].tracks if t.id == "entry")
    assert entry.position == pytest.approx([1.0, 1.0]) and not entry.velocity.any()


def test_frames_not_newer_than_the_last_one_are_left_out_and_counted():
    mission = load_mission(f"{MISSIONS}/demo.yaml")
    tracker = Tracker(RoomCatalog.from_mission(mission))
    drones = {d.name: d.initial_position for d in mission.drones}
    assert tracker.on_frame(_frame(5, drones)).states
    for k in (5, 3):  # the same instant again, then a source whose clock went back
        assert not tracker.on_frame(_frame(k, drones)).states
    assert (tracker.frames, tracker.stale_frames) == (1, 2)


def test_when_frames_stop_coming_at_all_a_silence_marks_the_drones_lost_and_a_frame_brings_them_back():
    """A bridge that stops (or whose clock went back) sends no frame the tracker can fuse: loss counted on frames
    alone would never come. The process calls on_silence with the newest frame's time plus the wall time since."""
    mission, tracker = _demo_tracker()
    drones = {d.name: d.initial_position for d in mission.drones}
    tracker.on_frame(_frame(0, drones))
    assert not tracker.on_silence(0.2)  # under the loss timeout: nothing to say
    assert not tracker.on_silence(-5.0)  # not after the newest frame: nothing
    silent = tracker.on_silence(1.0)
    assert sorted(e.drone for e in silent.events if e.kind == "tracking_lost") == sorted(drones)
    assert len(silent.states) == len(drones) and all(s.lost and s.stamp_s == 0.0 for s in silent.states)
    assert silent.snapshot is not None and all(s.lost for s in silent.snapshot.states)
    assert not tracker.on_silence(1.5)  # said once
    back = tracker.on_frame(_frame(int(1.6 * RATE), drones))
    assert sorted(e.drone for e in back.events if e.kind == "tracking_regained") == sorted(drones)
    assert not any(s.lost for s in back.states)


def test_a_source_whose_frame_ids_repeat_still_gets_every_frame_published():
    mission = load_mission(f"{MISSIONS}/demo.yaml")
    tracker = Tracker(RoomCatalog.from_mission(mission))
    drones = {d.name: d.initial_position for d in mission.drones}
    for k in range(3):  # a bridge that always sends frame 0, at advancing times
        out = tracker.on_frame(replace(_frame(k, drones), frame=0))
        assert len(out.states) == len(drones) and out.states[0].stamp_s == pytest.approx(k / RATE)


def test_obstacles_come_from_moving_bodies_and_the_static_map():
    mission = load_mission(f"{MISSIONS}/gate.yaml")
    tracker = Tracker(RoomCatalog.from_mission(mission))
    drones = {d.name: d.initial_position for d in mission.drones}
    for k in range(240):  # "entry" moves along y at 0.5 m/s; "exit" is never seen
        out = tracker.on_frame(_frame(k, {**drones, "entry": (-2.0, -1.0 + 0.5 * k / RATE, 1.0)}))
    tracks = {t.id: t for t in out.tracks[keys.OBSTACLE_TRACKS].tracks}
    assert set(tracks) == {"gate-north", "gate-north-outer", "gate-south", "gate-south-outer", "entry"}
    entry = tracks["entry"]
    assert entry.radius == 0.2 and entry.position == pytest.approx([-2.0, -1.0 + 0.5 * 239 / RATE], abs=0.01)
    assert entry.velocity == pytest.approx([0.0, 0.5], abs=0.05)
    assert tracks["gate-north"].position.tolist() == [0.0, 2.75] and tracks["gate-north"].radius == 0.25
    assert not tracks["gate-north"].velocity.any()
    later = tracker.on_frame(_frame(240 + 2 * 120, drones))  # unseen for 2 s: the track is dropped
    assert "entry" not in {t.id for t in later.tracks[keys.OBSTACLE_TRACKS].tracks}


def test_each_group_sees_the_airborne_drones_of_the_other_group_as_obstacles():
    mission = load_mission(f"{MISSIONS}/crossing.yaml")
    tracker = Tracker(RoomCatalog.from_mission(mission))
    bodies = {d.name: (d.initial_position[0], d.initial_position[1], 1.0) for d in mission.drones}
    bodies["cf12"] = mission.robots["cf12"].initial_position  # still on the floor: no obstacle to anybody
    for k in range(30):
        out = tracker.on_frame(_frame(k, bodies))
    red = {t.id: t for t in out.tracks[keys.group_obstacle_tracks("red")].tracks}
    blue = {t.id: t for t in out.tracks[keys.group_obstacle_tracks("blue")].tracks}
    assert set(red) == {"cf7", "cf8", "cf9", "cf10", "cf11"}
    assert set(blue) == {"cf1", "cf2", "cf3", "cf4", "cf5", "cf6"}
    assert not out.tracks[keys.OBSTACLE_TRACKS].tracks
    cf7 = red["cf7"]
    assert cf7.position == pytest.approx([2.1, 1.8], abs=0.005) and cf7.radius == 0.2
    assert cf7.covariance.shape == (4, 4) and cf7.covariance[0, 0] < 1e-5


def test_two_bodies_with_one_name_are_refused_by_the_mission_checks():
    """gs validate passed them, and the sim and the tracker refused them at their start."""
    text = open(f"{MISSIONS}/gate.yaml").read().replace("name: entry", "name: cf1")
    from groundstation.mission import load_mission_text
    with pytest.raises(InputError, match=r"obstacles.dynamic\[0\].name: 'cf1' is already the name of robots.cf1"):
        load_mission_text(text, "gate.yaml")


def test_gs_tracker_refuses_ticks_only_in_realtime():
    from groundstation.processes.common import BusOptions
    from groundstation.processes.tracker import TrackerOptions, run

    with pytest.raises(InputError, match="--state-hz: 0 publishes only at lockstep ticks"):
        run(TrackerOptions(f"{MISSIONS}/demo.yaml", BusOptions(), lockstep=False, state_hz=0.0))


def test_realtime_states_go_out_at_four_times_the_planner_rate_by_default() -> None:
    mission = load_mission(f"{MISSIONS}/aero.yaml")  # planner 10 Hz, mocap 120 Hz
    assert tracking_config(mission, lockstep=False, state_hz=None).state_hz == 40.0
    assert tracking_config(mission, lockstep=True, state_hz=None).state_hz == 0.0  # lockstep: at ticks
    assert tracking_config(mission, lockstep=False, state_hz=120.0).state_hz == 120.0  # --state-hz wins
    slow_mocap = replace(mission, drivers=replace(mission.drivers, mocap=replace(mission.drivers.mocap, rate_hz=30.0)))
    assert tracking_config(slow_mocap, lockstep=False, state_hz=None).state_hz is None  # every frame
