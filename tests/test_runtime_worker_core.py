"""A worker's pure part (groundstation.runtime.worker_core): bus state -> planner inputs -> Plan and Setpoint."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest
import torch

from groundstation.bus.payloads import DroneState, ObstacleTrack, ObstacleTracks, Plan
from groundstation.mission import load_mission
from groundstation.planner import PlannerConfig
from groundstation.planner.sampled_pattern import SampledPattern
from groundstation.runtime.formation import pattern_update
from groundstation.runtime.worker_core import (BusView, HostedPlanner, Predictor, SwarmInfo, next_height,
                                               planning_problem, setpoints, shared_plans)

CROSSING = load_mission("mission_files/crossing.yaml")  # red cf1-cf6, blue cf7-cf12
INFO = SwarmInfo.of(CROSSING)
CFG = PlannerConfig.from_mapping({**CROSSING.planner, "samples": 32, "horizon": 6, "collision": {"potential": "distance"}})
PREDICTOR = Predictor(CFG, torch.device("cpu"), torch.float32)
PATTERN = pattern_update(CROSSING, 0, {"red": 6, "blue": 6}, start_s=0.0, stamp_s=0.0)


def _state(name: str, xyz, v=(0.0, 0.0, 0.0), t: float = 0.0, frame: int = 7) -> DroneState:
    return DroneState(drone=name, stamp_s=t, frame_id=frame, position=xyz, velocity=v, covariance=np.eye(6) * 1e-4,
                      lost=False)


def _states(t: float = 0.0) -> dict[str, DroneState]:
    return {r.name: _state(r.name, [r.initial_position[0], r.initial_position[1], 1.0], t=t) for r in CROSSING.drones}


def _plan(name: str, group: str, start, velocity, stamp_s: float) -> Plan:
    steps = np.arange(CFG.horizon + 1)[:, None] * CFG.dt
    xy = np.asarray(start) + steps * np.asarray(velocity)
    return Plan(drone=name, group=group, worker="w1", cycle=0, tick=0, stamp_s=stamp_s, dt_s=CFG.dt,
                trajectory=np.c_[xy, np.ones(len(xy))], covariance=np.tile(np.eye(3) * 1e-4, (len(xy), 1, 1)),
                planner_hz=10.0)


def _view(states=None, plans=None, tracks=None, swarm=None) -> BusView:
    states = states or _states()
    return BusView(states=states, plans=plans or {}, tracks=tracks or {}, swarm=frozenset(swarm or states), pattern=PATTERN)


def _valid_means(entities, problem: int) -> np.ndarray:
    """[J, H+1, 2] of the valid entities of one problem (float64)."""
    return entities.mean[problem, 0][entities.valid[problem, 0]].double().numpy()


def _points(xy) -> set[tuple[float, float]]:
    """Positions [..., 2] as a set of (x, y) rounded to the cm."""
    return {(round(float(x), 2), round(float(y), 2)) for x, y in np.asarray(xy, dtype=float).reshape(-1, 2)}


def test_a_batch_of_two_groups_sees_only_its_own_group_as_neighbours_and_occupants():
    problem = planning_problem(["cf1", "cf7"], _view(), INFO, 0.0, PREDICTOR)
    assert problem.state.shape == (2, 1, 4) and problem.drones == ("cf1", "cf7")
    red_xy = _points([r.initial_position[:2] for r in CROSSING.drones if r.group == "red"])
    blue_xy = _points([r.initial_position[:2] for r in CROSSING.drones if r.group == "blue"])
    red_now = _points(_valid_means(problem.context.neighbours, 0)[:, 0])
    blue_now = _points(_valid_means(problem.context.neighbours, 1)[:, 0])
    assert red_now <= red_xy and len(red_now) == 5 and blue_now <= blue_xy and len(blue_now) == 5
    assert _points(problem.context.occupants[0][problem.context.occupant_valid[0]]) == red_xy
    # each problem is measured against its own group's region
    phi = problem.context.pattern.sdf(torch.tensor([[[-1.5, -1.5]], [[-1.5, -1.5]]]))
    assert phi[0, 0] < 0 < phi[1, 0]


def test_neighbours_plans_are_rolled_forward_by_their_age_and_stale_or_foreign_ones_are_not_used():
    states = _states(t=0.2)
    plans = {"cf2": _plan("cf2", "red", [-1.5, -1.8], [0.5, 0.0], stamp_s=0.0),  # two cycles old
             "cf3": _plan("cf3", "red", [-0.9, -1.8], [0.5, 0.0], stamp_s=-5.0),  # older than the horizon
             "cf7": _plan("cf7", "blue", [2.1, 1.8], [-0.5, 0.0], stamp_s=0.1)}  # another group's plan
    problem = planning_problem(["cf1"], _view(states, plans), INFO, 0.2, PREDICTOR)
    means = _valid_means(problem.context.neighbours, 0)
    starts = _points(means[:, 0])
    assert (-1.4, -1.8) in starts  # cf2's plan point 2 (0.2 s at 0.5 m/s): its plan slid two steps
    assert (-0.9, -1.8) in starts  # cf3's stale plan is replaced by its motion-capture state
    assert not any(x > 0 for x, _ in starts)  # nothing from blue
    cf2 = next(m for m in means if abs(m[0][0] + 1.4) < 1e-2)
    assert cf2[-1][0] - cf2[0][0] == pytest.approx(0.5 * CFG.dt * CFG.horizon, abs=1e-3)


def test_the_neighbours_are_those_whose_plans_come_closest_not_the_nearest_now():
    """cf6, the farthest of cf1's group, flies at it; cf5, nearer now, hovers: with room for three, cf6 is seen
    (as the batch simulator ranks them), so that a drone crossing the swarm is seen before it arrives."""
    cfg = PlannerConfig.from_mapping({**CROSSING.planner, "samples": 32, "horizon": 6, "max_neighbours": 3,
                                      "collision": {"potential": "distance"}})
    plans = {"cf1": _plan("cf1", "red", [-2.1, -1.8], [0.0, 0.0], stamp_s=0.1),
             "cf2": _plan("cf2", "red", [-1.5, -1.8], [1.0, 0.0], stamp_s=0.1),  # 0.6 m now, then away
             "cf4": _plan("cf4", "red", [-2.1, -1.2], [0.0, 1.0], stamp_s=0.1),  # 0.6 m now, then away
             "cf5": _plan("cf5", "red", [-1.5, -1.2], [0.0, 0.0], stamp_s=0.1),  # 0.85 m, hovering
             "cf6": _plan("cf6", "red", [-0.9, -1.2], [-2.0, -1.0], stamp_s=0.1)}  # 1.34 m, at cf1 in 0.6 s
    problem = planning_problem(["cf1"], _view(_states(t=0.1), plans), INFO, 0.1, Predictor(cfg, "cpu", torch.float32))
    starts = _points(_valid_means(problem.context.neighbours, 0)[:, 0])
    assert starts == {(-1.5, -1.8), (-2.1, -1.2), (-0.9, -1.2)}


def test_a_neighbour_is_never_ranked_farther_than_it_is_now():
    """cf2's shared plan says it is 2.6 m off and leaving, but motion capture has it 0.4 m from cf1, nearer than
    cf4 (0.6 m, hovering): with room for one, cf2 is seen (through its plan, the neighbours' model)."""
    cfg = PlannerConfig.from_mapping({**CROSSING.planner, "samples": 32, "horizon": 6, "max_neighbours": 1,
                                      "collision": {"potential": "distance"}})
    states = _states(t=0.1)
    states["cf2"] = _state("cf2", [-1.7, -1.8, 1.0], t=0.1)
    plans = {"cf2": _plan("cf2", "red", [0.5, -1.8], [1.0, 0.0], stamp_s=0.1)}
    problem = planning_problem(["cf1"], _view(states, plans), INFO, 0.1, Predictor(cfg, "cpu", torch.float32))
    assert _points(_valid_means(problem.context.neighbours, 0)[:, 0]) == {(0.5, -1.8)}


def test_a_group_that_does_not_share_plans_sees_its_members_through_motion_capture():
    info = dataclasses.replace(INFO, share_plans={"red": False, "blue": False})
    plans = {"cf2": _plan("cf2", "red", [-1.5, -1.8], [0.5, 0.0], stamp_s=0.0)}
    states = _states(t=0.1)
    states["cf2"] = _state("cf2", [-1.5, -1.8, 1.0], v=(0.0, 0.3, 0.0), t=0.1)
    problem = planning_problem(["cf1"], _view(states, plans), info, 0.1, PREDICTOR)
    cf2 = next(m for m in _valid_means(problem.context.neighbours, 0) if abs(m[0][0] + 1.5) < 1e-6)
    assert cf2[1] == pytest.approx([-1.5, -1.8 + 0.3 * CFG.dt], abs=1e-5)  # constant velocity, not the plan


def test_obstacles_are_the_groups_tracks_and_members_that_left_the_swarm_near_the_flight_height():
    states = _states()
    states["cf2"] = _state("cf2", [-1.5, -1.8, 0.9])  # left the swarm, still up: an obstacle
    states["cf3"] = _state("cf3", [-0.9, -1.8, 0.0])  # landed: nothing
    track = ObstacleTrack(id="cf7", position=[0.5, 0.5], velocity=[-1.0, 0.0], covariance=np.eye(4) * 1e-3, radius=0.2)
    tracks = {"red": ObstacleTracks(stamp_s=0.0, frame_id=7, tracks=(track,))}
    swarm = set(states) - {"cf2", "cf3"}
    problem = planning_problem(["cf1"], _view(states, tracks=tracks, swarm=swarm), INFO, 0.0, PREDICTOR)
    obstacles = _valid_means(problem.context.obstacles, 0)
    assert len(obstacles) == 2
    assert obstacles[0][2] == pytest.approx([0.5 - 2 * CFG.dt, 0.5], abs=1e-5)  # the track, predicted
    assert obstacles[1][0] == pytest.approx([-1.5, -1.8])
    neighbours = _points(_valid_means(problem.context.neighbours, 0)[:, 0])
    assert (-1.5, -1.8) not in neighbours and (-0.9, -1.8) not in neighbours


def test_states_and_tracks_are_aged_on_their_own_clock_when_the_planner_runs_on_unix_time():
    # wall-clock mode: the sim stamps states and tracks from its start (t = 20 s here); the sequencer and the
    # workers plan on Unix time. The obstacles must be predicted over their age on the sim's clock (50 ms),
    # not over the difference of the two clocks (which put them tens of thousands of km away).
    unix_now = 1.8e9
    states = {name: dataclasses.replace(s, stamp_s=20.0) for name, s in _states().items()}
    states["cf2"] = _state("cf2", [-1.5, -1.8, 0.9], v=(1.0, 0.0, 0.0), t=20.0)  # left the swarm: an obstacle
    track = ObstacleTrack(id="cf7", position=[0.5, 0.5], velocity=[-1.0, 0.0], covariance=np.eye(4) * 1e-3, radius=0.2)
    tracks = {"red": ObstacleTracks(stamp_s=20.0, frame_id=7, tracks=(track,))}
    view = _view(states, tracks=tracks, swarm=set(states) - {"cf2"})
    problem = planning_problem(["cf1"], view, INFO, unix_now, PREDICTOR, sensed_s=20.05)
    obstacles = _valid_means(problem.context.obstacles, 0)
    assert obstacles[0][0] == pytest.approx([0.5 - 0.05, 0.5], abs=1e-4)  # the track, 50 ms on
    assert obstacles[1][0] == pytest.approx([-1.5 + 0.05, -1.8], abs=1e-4)  # the drone that left, 50 ms on


def test_height_ramps_at_the_climb_speed():
    assert next_height(1.0, 0.05, 0.1) == pytest.approx((0.96, -0.4))
    assert next_height(0.07, 0.05, 0.1) == pytest.approx((0.05, -0.2))
    assert next_height(1.0, 1.0, 0.1) == (1.0, 0.0)


def test_payloads_share_the_plan_and_set_the_half_step_reference():
    states = _states(t=3.0)
    states["cf1"] = _state("cf1", [-2.1, -1.8, 1.0], t=3.0, frame=360)
    view = _view(states)
    problem = planning_problem(["cf1", "cf4"], view, INFO, 3.0, PREDICTOR)
    planner = HostedPlanner(CFG, "cpu")
    plan = planner.plan(problem)
    heights = {"cf1": (0.96, -0.4), "cf4": (1.0, 0.0)}
    shared, _ = shared_plans(problem, plan, INFO, PREDICTOR, worker="w3", cycle=4, tick=30, now_s=3.0, planner_hz=9.5,
                             heights=heights)
    setpoint, _ = setpoints(problem, plan, PREDICTOR, cycle=4, tick=30, now_s=3.0, heights=heights)
    assert shared.drone == "cf1" and shared.group == "red" and shared.worker == "w3"
    assert shared.tick == 30 and shared.stamp_s == 3.0
    assert shared.trajectory.shape == (CFG.horizon + 1, 3) and np.all(shared.trajectory[:, 2] == 0.96)
    traces = np.trace(shared.covariance[:, :2, :2], axis1=1, axis2=2)
    assert np.all(np.diff(traces) > 0)  # uncertainty grows along the horizon
    assert setpoint.frame_id == 360 and setpoint.frame_stamp_s == 3.0 and setpoint.tick == 30
    assert setpoint.position[:2] == pytest.approx((shared.trajectory[0, :2] + shared.trajectory[1, :2]) / 2)
    assert setpoint.position[2] == 0.96 and setpoint.velocity[2] == -0.4
    v = plan.states[0, 0, :, 2:].double().numpy()
    assert setpoint.acceleration[:2] == pytest.approx((v[1] - v[0]) / CFG.dt, abs=1e-4)


def test_a_drone_keeps_its_warm_start_when_the_hosted_set_changes():
    planner = HostedPlanner(CFG, "cpu")
    planner.plan(planning_problem(["cf1", "cf2"], _view(), INFO, 0.0, PREDICTOR))
    cf2_nominal = planner.planner.nominal[1].clone()
    planner._reorder(("cf2", "cf3"))
    assert torch.equal(planner.planner.nominal[0], cf2_nominal)
    assert torch.count_nonzero(planner.planner.nominal[1]) == 0


def test_a_warm_up_builds_what_a_first_cycle_builds_and_leaves_the_cycles_after_it_as_they_were(monkeypatch):
    problem = planning_problem(["cf1", "cf2"], _view(), INFO, 0.0, PREDICTOR)
    sampled = []
    sample = SampledPattern.sample
    monkeypatch.setattr(SampledPattern, "sample", staticmethod(lambda *a, **k: sampled.append(1) or sample(*a, **k)))
    cold, warm = HostedPlanner(CFG, "cpu"), HostedPlanner(CFG, "cpu")
    warm.warm_up(problem)
    assert len(sampled) == 1 and warm.planner.nominal is None  # the pattern's SDF sampled; no warm start kept
    for _ in range(3):
        assert torch.equal(cold.plan(problem).controls, warm.plan(problem).controls)  # the same samples drawn
    assert len(sampled) == 2  # the cold planner's first cycle; the warm one kept its sampled SDF


def test_a_moving_pattern_is_given_where_it_will_be_over_the_horizon_and_a_static_one_is_not():
    assert planning_problem(["cf1"], _view(), INFO, 0.0, PREDICTOR).context.pattern_shift is None
    sysu = load_mission("mission_files/sysu.yaml")  # phase S1: the centre travels +x at 0.9 m/s from t = 0
    moving = pattern_update(sysu, 0, {"default": len(sysu.drones)}, start_s=0.0, stamp_s=0.0)
    states = {r.name: _state(r.name, [r.initial_position[0], r.initial_position[1], 1.0], t=2.0) for r in sysu.drones}
    view = BusView(states=states, plans={}, tracks={}, swarm=frozenset(states), pattern=moving)
    cfg = PlannerConfig.from_mapping({**sysu.planner, "samples": 32, "horizon": 6})
    problem = planning_problem(["cf1", "cf2"], view, SwarmInfo.of(sysu), 2.0, Predictor(cfg, torch.device("cpu"),
                                                                                           torch.float32))
    expected = np.stack([[0.9 * cfg.dt * k, 0.0] for k in range(1, 7)])
    shift = problem.context.pattern_shift.double().numpy()
    assert shift.shape == (2, 6, 2) and np.allclose(shift, expected, atol=1e-5)


def test_a_worker_predicts_neighbours_with_the_missions_model_and_shares_its_covariance():
    """sysu.yaml's tight neighbour model (prediction.neighbours) reaches the worker: the covariance it shares
    with its plans grows less along the horizon than under the default model, as in the batch bench."""
    sysu = load_mission("mission_files/sysu.yaml")
    tight = Predictor.for_mission(CFG, sysu, torch.device("cpu"))
    assert (tight.neighbour_config.acceleration_std, tight.neighbour_config.velocity_std) == (0.1, 0.02)
    default = Predictor.for_mission(CFG, load_mission("mission_files/aero.yaml"), torch.device("cpu"))
    assert default.neighbour_config == PREDICTOR.neighbour_config
    horizon_var = [p.own_covariance(1)[0, -1, 0, 0].item() for p in (tight, default)]
    assert horizon_var[0] < 0.1 * horizon_var[1]
