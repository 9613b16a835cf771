"""The planner in closed loop: reaching a goal, and the one-drone worker case."""

import torch

from groundstation.patterns import Circle
from groundstation.planner import Entities, GrfMppi, PlannerConfig, PlanningContext
from groundstation.planner.energies import UNARY_TERMS


def goal_energy(rollout, context, cfg):
    """A single quadratic goal cost |p - (2, 1)|^2 at every step, [B, N, K, H]."""
    return (rollout.future_positions - torch.tensor([2.0, 1.0])).square().sum(dim=-1)


def test_a_quadratic_goal_cost_drives_the_agent_to_the_goal(monkeypatch):
    monkeypatch.setitem(UNARY_TERMS, "goal", goal_energy)
    cfg = PlannerConfig(energies=("goal", "control_effort"), collision=None, samples=256, temperature=0.1, seed=3)
    planner = GrfMppi(cfg)
    state = torch.zeros(1, 1, 4)
    ctx = PlanningContext(pattern=Circle((0.0, 0.0), 1.0), occupants=torch.zeros(1, 0, 2))
    for _ in range(60):
        plan = planner.step(state, ctx)
        state = cfg.dynamics.step(state, plan.control, cfg.dt)
    assert torch.linalg.vector_norm(state[0, 0, :2] - torch.tensor([2.0, 1.0])) < 0.1
    assert torch.linalg.vector_norm(state[0, 0, 2:]) < 0.3  # it arrives and stays


def test_one_drone_worker_avoids_a_neighbour_given_as_an_entity():
    """B = N = 1: the neighbour's plan arrives over the bus and sits right on the straight path."""
    cfg = PlannerConfig.from_mapping({"samples": 256, "energies": ["boundary", "attraction", "control_effort"], "seed": 1})
    pattern = Circle((3.0, 0.0), 1.0)
    planner = GrfMppi(cfg)
    state = torch.tensor([[[0.0, 0.0, 0.0, 0.0]]])
    neighbour_at = torch.tensor([1.5, 0.0])
    min_gap = float("inf")
    for _ in range(40):
        others = torch.cat((state[0, :, :2], neighbour_at[None]), dim=0)[None]  # swarm positions [1, 2, 2]
        ctx = PlanningContext(pattern=pattern, occupants=others,
                              neighbours=Entities.shared(neighbour_at.expand(1, 1, cfg.horizon + 1, 2), radius=0.2))
        plan = planner.step(state, ctx)
        assert plan.control.shape == (1, 1, 2) and plan.trajectory.shape == (1, 1, cfg.horizon + 1, 2)
        state = cfg.dynamics.step(state, plan.control, cfg.dt)
        min_gap = min(min_gap, float(torch.linalg.vector_norm(state[0, 0, :2] - neighbour_at)))
    assert float(pattern.sdf(state[0, 0, :2])) < 0.0  # it got into the pattern
    assert min_gap > 0.4  # without touching the neighbour (2 x 0.2 m)
