"""The fixed-wing (unicycle) model: any control respects the stall, speed and turn-rate limits; chosen by vehicle."""

import math

import pytest
import torch

from groundstation.errors import InputError
from groundstation.mission import load_mission, load_mission_text
from groundstation.planner import DYNAMICS_MODELS, GrfMppi, PlannerConfig, PlanningContext, build_dynamics, rollout
from groundstation.planner.dynamics.unicycle import Unicycle
from groundstation.patterns import build_pattern

LIMITS = Unicycle(min_speed=1.5, max_speed=14.0, max_accel=4.0, max_turn_rate=0.5)
DT = 0.1


def _extreme_controls(gen: torch.Generator, *shape: int) -> torch.Tensor:
    """Controls from tiny to absurd (|u| up to 1e6), both signs, including exact zeros."""
    magnitude = 10.0 ** (torch.rand(*shape, 2, generator=gen) * 12 - 6)
    sign = torch.randint(0, 3, (*shape, 2), generator=gen) - 1  # -1, 0, +1
    return magnitude * sign


def _course_rate(states: torch.Tensor) -> torch.Tensor:
    """|d heading / dt| between consecutive states [..., T, 4] -> [..., T-1] rad/s (wrapped differences)."""
    d = states[..., 1:, 2] - states[..., :-1, 2]
    return torch.remainder(d + math.pi, 2 * math.pi).sub(math.pi).abs() / DT


def test_any_sampled_control_keeps_speed_and_turn_rate_within_the_limits():
    gen = torch.Generator().manual_seed(0)
    start = LIMITS.state_from(torch.randn(64, 2, generator=gen) * 50, torch.randn(64, 2, generator=gen) * 30)
    controls = _extreme_controls(gen, 64, 1, 200, 1).squeeze(1)  # [B, H, K=1, 2]
    r = rollout(LIMITS, start.unsqueeze(1), controls.unsqueeze(1), DT)  # B problems, one agent
    states = torch.cat((start[:, None, None], r.states[:, 0]), dim=1)[:, :, 0]  # [B, H+1, 4]
    speed = states[..., 3]
    assert float(speed.min()) >= 1.5 and float(speed.max()) <= 14.0
    assert float(_course_rate(states).max()) <= 0.5 + 1e-4
    # the ground speed seen in the positions is the state's speed (semi-implicit Euler)
    hop = (states[:, 1:, :2] - states[:, :-1, :2]).norm(dim=-1) / DT
    torch.testing.assert_close(hop, speed[:, 1:], atol=1e-3, rtol=1e-4)
    # the rollout reports the feasible controls it applied
    assert float(r.controls[..., 0].abs().max()) <= 4.0 and float(r.controls[..., 1].abs().max()) <= 0.5


def test_step_clamps_even_non_finite_controls_into_the_box():
    x = LIMITS.state_from(torch.zeros(3, 2), torch.tensor([[9.8, 0.0]] * 3))
    u = torch.tensor([[math.inf, -math.inf], [-math.inf, math.inf], [1e30, -1e30]])
    nxt = LIMITS.step(x, u, DT)
    assert nxt[:, 3].tolist() == pytest.approx([10.2, 9.4, 10.2])
    assert (nxt[:, 2].abs() - 0.05).abs().max() < 1e-6


def test_a_stalled_start_is_lifted_to_the_minimum_speed_and_cruise_is_held():
    x = LIMITS.state_from(torch.zeros(2), torch.zeros(2))  # "at rest" is not a fixed-wing state
    assert x.tolist() == pytest.approx([0.0, 0.0, 0.0, 1.5])
    cruise = LIMITS.state_from(torch.zeros(2), torch.tensor([0.0, 9.8]))
    assert cruise[2] == pytest.approx(math.pi / 2) and cruise[3] == pytest.approx(9.8)
    torch.testing.assert_close(LIMITS.velocity(cruise), torch.tensor([0.0, 9.8]), atol=1e-5, rtol=0)
    after = LIMITS.step(cruise, torch.zeros(2), DT)
    torch.testing.assert_close(after[:2], torch.tensor([0.0, 0.98]), atol=1e-5, rtol=0)


def test_the_planner_flies_a_unicycle_unchanged_and_its_plans_respect_the_limits():
    cfg = PlannerConfig.from_mapping({"samples": 64, "horizon": 10, "noise_std": [50.0, 20.0], "dynamics": {"model": "unicycle"},
                                      "agent_radius": 0.5, "sdf_grid_spacing": 0.0,
                                      "attraction": {"bandwidth": 2.0, "r_occupy": 2.0, "grid_spacing": 0.5}})
    planner = GrfMppi(cfg)
    pos = torch.tensor([[[0.0, 0.0], [0.0, 6.0], [-6.0, 3.0]]])
    state = cfg.dynamics.state_from(pos, torch.tensor([9.8, 0.0]).expand(1, 3, 2))
    pattern = build_pattern({"name": "circle", "centre": [20.0, 3.0]}, agents=3, area_per_agent=14.0)
    plan = planner.step(state, PlanningContext(pattern=pattern, occupants=pos))
    assert plan.controls[..., 0].abs().max() <= 3.0 and plan.controls[..., 1].abs().max() <= 0.5
    speed = plan.states[..., 3]
    assert float(speed.min()) >= 1.5 and float(speed.max()) <= 15.0


def test_the_model_is_chosen_by_name_and_checks_its_limits():
    assert DYNAMICS_MODELS["unicycle"] is Unicycle
    assert build_dynamics({"model": "unicycle", "max_turn_rate": 0.3}) == Unicycle(max_turn_rate=0.3)
    with pytest.raises(InputError, match=r"planner\.dynamics\.max_speed: expected at least min_speed"):
        PlannerConfig.from_mapping({"dynamics": {"model": "unicycle", "min_speed": 5.0, "max_speed": 4.0}})
    with pytest.raises(InputError, match=r"planner\.dynamics\.max_turn_rate"):
        PlannerConfig.from_mapping({"dynamics": {"model": "unicycle", "max_turn_rate": -1.0}})


def test_the_fixed_wing_mission_selects_the_unicycle_by_vehicle_type():
    mission = load_mission("mission_files/fixed_wing.yaml")
    cfg = PlannerConfig.from_mapping(mission.planner)
    assert isinstance(cfg.dynamics, Unicycle)
    assert (cfg.dynamics.min_speed, cfg.dynamics.max_turn_rate) == (1.5, 0.5)


_TINY = """
name: tiny
arena: {{size: [100, 100], ceiling: 50}}
robot_types:
  glider: {{radius: 0.5, vehicle: fixed_wing}}
robots:
  p1: {{uri: radio://0/80/2M/E7E7E7E701, initial_position: [0, 0, 0], type: glider}}
  p2: {{uri: radio://0/80/2M/E7E7E7E702, initial_position: [5, 0, 0], type: {second}}}
area_per_agent: 14.0
planner: {planner}
phases:
  - {{name: fly, pattern: circle, trigger: {{type: timeout, after_s: 5}}}}
"""


def test_a_fixed_wing_type_fills_in_the_model_and_refuses_another():
    m = load_mission_text(_TINY.format(second="glider", planner="{samples: 64}"))
    assert m.planner["dynamics"]["model"] == "unicycle"
    with pytest.raises(InputError, match=r"planner\.dynamics\.model: expected 'unicycle'.*found 'double_integrator'"):
        load_mission_text(_TINY.format(second="glider", planner="{dynamics: {model: double_integrator}}"))
    with pytest.raises(InputError, match=r"robots\.p2\.type: a quadrotor among fixed_wings"):
        load_mission_text(_TINY.format(second="cf21", planner="{}"))
