"""Moving patterns: the shifted SDF, the centre along a path, waypoint arrival, the planner's moving frame, the schedule."""

import math

import pytest
import torch

from groundstation.experiments.batch_sim import simulate
from groundstation.experiments.mission_sim import MissionSchedule
from groundstation.mission import load_mission
from groundstation.patterns import build_pattern, inside_lattice
from groundstation.patterns.moving import PathMotion, WaypointArrival, horizon_shift
from groundstation.planner import PlannerConfig, PlanningContext, rollout
from groundstation.planner.dynamics import DoubleIntegrator
from groundstation.planner.energies import attraction, boundary


def test_a_moving_patterns_sdf_is_the_static_one_shifted():
    gen = torch.Generator().manual_seed(1)
    s = build_pattern("S", agents=30)
    motion = PathMotion(((10.0, 0.0), (30.0, 0.0), (30.0, 6.0)), speed=1.0)
    p = torch.randn(500, 2, generator=gen, dtype=torch.float64) * 4
    for t in (0.0, 7.5, 23.0, 40.0):
        c = motion.centre(t)
        moved = s.translated(c)
        torch.testing.assert_close(moved.sdf(p + torch.tensor(c, dtype=torch.float64)), s.sdf(p))
        assert moved.bounds == pytest.approx(tuple(b + c[k % 2] for k, b in enumerate(s.bounds)))


def test_the_centre_runs_along_the_polyline_at_its_speed_and_stops_at_the_end():
    motion = PathMotion(((0.0, 0.0), (3.0, 4.0), (3.0, 10.0)), speed=2.0)
    assert (motion.length, motion.duration) == (11.0, 5.5)
    assert motion.centre(-1.0) == (0.0, 0.0) and motion.centre(1.25) == pytest.approx((1.5, 2.0))
    assert motion.centre(3.5) == pytest.approx((3.0, 6.0)) and motion.centre(99.0) == (3.0, 10.0)
    assert not motion.arrived(5.49) and motion.arrived(5.5)
    with pytest.raises(ValueError, match="repeats"):
        PathMotion(((0.0, 0.0), (0.0, 0.0)), speed=1.0)


def test_a_waypoint_trigger_fires_once_when_the_centre_arrives():
    motion = PathMotion(((0.0, 0.0), (5.0, 0.0)), speed=1.0)
    latch = WaypointArrival((5.0, 0.0))
    fired = [latch.update(motion.centre(0.1 * k)) for k in range(80)]
    assert fired.count(True) == 1 and fired.index(True) == 50  # at t = 5.0 s, then never again
    coarse = WaypointArrival((5.0, 0.0), tolerance=0.01)
    # a centre that steps over the waypoint between two updates has still arrived
    assert [coarse.update(c) for c in ((4.0, 0.0), (6.0, 0.0), (5.0, 0.0))] == [False, True, False]


def test_the_horizon_shift_follows_the_schedule_and_holds_at_its_end():
    centres = torch.tensor([[0.1 * k, 0.0] for k in range(6)])
    shift = horizon_shift(centres, 3, 4)
    torch.testing.assert_close(shift[:, 0], torch.tensor([0.1, 0.2, 0.2, 0.2]))


def test_the_planner_scores_rollout_step_k_against_the_pattern_where_it_will_be():
    cfg = PlannerConfig.from_mapping({"samples": 8, "horizon": 5, "sdf_grid_spacing": 0.0})
    gen = torch.Generator().manual_seed(3)
    state = DoubleIntegrator().state_from(torch.randn(1, 4, 2, generator=gen), torch.zeros(1, 4, 2))
    r = rollout(DoubleIntegrator(), state, torch.randn(1, 4, 5, 8, 2, generator=gen), 0.1)
    circle = build_pattern({"name": "circle", "centre": [0.0, 0.0]}, agents=4)
    shift = torch.tensor([[[0.3 * (k + 1), -0.1 * (k + 1)] for k in range(5)]])
    moving = PlanningContext(pattern=circle, occupants=state[..., :2], pattern_shift=shift)
    got = boundary.energy(r, moving, cfg)  # [B, N, K, H]
    for k in range(5):
        at_k = PlanningContext(pattern=circle.translated(shift[0, k].tolist()), occupants=state[..., :2])
        torch.testing.assert_close(got[..., k], boundary.energy(r, at_k, cfg)[..., k])
    # the attraction sees the unoccupied set carried along with the pattern
    assert not torch.equal(attraction.energy(r, moving, cfg), attraction.energy(r, PlanningContext(circle, state[..., :2]), cfg))


def test_the_sysu_mission_switches_s_y_s_u_exactly_at_its_waypoints():
    mission = load_mission("mission_files/sysu.yaml")
    schedule = MissionSchedule.from_mission(mission, 0.1)
    assert [s.pattern_name for s in schedule.spans] == ["S", "Y", "S", "U"]
    assert 1000 <= schedule.steps <= 1100 and schedule.centres.shape == (schedule.steps + 1, 2)
    for span, phase in zip(schedule.spans, mission.phases):
        # the centre stands on the phase's waypoint at its last step, and only there
        at_end = (schedule.centres[span.first : span.last + 1] - torch.tensor(phase.path[-1], dtype=torch.float64)).norm(dim=-1)
        assert float(at_end[-1]) < 1e-9 and float(at_end[:-1].min()) > 0
    # consecutive phases join: no jump of the centre at a transition
    hops = (schedule.centres[1:] - schedule.centres[:-1]).norm(dim=-1)
    assert float(hops.max()) <= max(p.speed for p in mission.phases) * 0.1 + 1e-9


def test_a_swarm_follows_a_moving_pattern_and_is_measured_where_the_pattern_is():
    class Schedule:
        def __init__(self, pattern, steps):
            self.base = pattern
            self.centres = torch.tensor([[0.08 * k, 0.0] for k in range(steps + 1)], dtype=torch.float64)

        def pattern(self, step):
            return self.base

    circle = build_pattern({"name": "circle", "centre": [0.0, 0.0]}, agents=8)
    steps = 30
    cfg = PlannerConfig.from_mapping({"samples": 64, "horizon": 10, "seed": 0, "energies": ["boundary", "attraction", "velocity"],
                                      "velocity": {"weight": 2.0}})
    start = torch.tensor([[[math.cos(a) * 0.9, math.sin(a) * 0.9] for a in torch.arange(8) * (2 * math.pi / 8)]])
    r = simulate(cfg, Schedule(circle, steps), start, steps)
    # the pattern travelled 2.4 m; the swarm went with it and covers it where it is now
    assert float(r.positions[-1, 0, :, 0].mean()) > 2.0
    assert float(r.coverage[-5:].mean()) > 0.85 and int(r.collisions.sum()) == 0
    lattice = inside_lattice(circle).to(torch.float32)
    from groundstation.metrics import cover_radius, coverage
    from groundstation.patterns import pattern_area
    here = coverage(r.positions[-1, 0] - torch.tensor([2.4, 0.0]), lattice, cover_radius(pattern_area(circle), 8))
    torch.testing.assert_close(r.coverage[-1, 0], here)
