"""The MPPI update (eq:monte_carlo), the warm start and the seeded sampler."""

import math

import pytest
import torch

from groundstation.patterns import Circle
from groundstation.planner import GrfMppi, PlannerConfig, PlanningContext
from groundstation.planner.sampler import mppi_weights, shift_nominal, weighted_controls


def effort_only(**changes) -> PlannerConfig:
    """A planner whose only energy is the control effort: S_k = w sum_t |u_t / a_max|^2."""
    return PlannerConfig(energies=("control_effort",), collision=None, **changes)


def context(batch: int = 1) -> PlanningContext:
    return PlanningContext(pattern=Circle((0.0, 0.0), 1.0), occupants=torch.zeros(batch, 0, 2))


def test_update_is_the_hand_computed_weighted_average():
    cfg = effort_only(samples=3, horizon=2, temperature=0.5)
    # three candidate sequences for one agent, [B, N, H, K, nu]; all feasible (|u| <= 3 m/s^2)
    u = torch.tensor([[[1.0, 0.0], [0.0, 2.0], [0.0, 0.0]], [[0.0, 1.0], [1.0, 1.0], [2.0, 0.0]]]).reshape(1, 1, 2, 3, 2)
    plan = GrfMppi(cfg).optimise(torch.zeros(1, 1, 4), context(), u)
    w_u, scale = cfg.control_effort.weight, cfg.dynamics.max_accel
    costs = [w_u * sum((u[0, 0, t, k] / scale).square().sum().item() for t in range(2)) for k in range(3)]
    best = min(costs)
    weights = [math.exp(-(c - best) / 0.5) for c in costs]
    weights = [w / sum(weights) for w in weights]
    expected = sum(weights[k] * u[0, 0, :, k] for k in range(3))
    torch.testing.assert_close(plan.controls[0, 0], expected)
    torch.testing.assert_close(plan.control[0, 0], expected[0])
    torch.testing.assert_close(plan.cost[0, 0], torch.tensor(best))


def test_weights_are_a_stable_softmax():
    costs = torch.tensor([1000.0, 1001.0, 1e6])  # exp(-1000) would underflow without the shift by min S
    w = mppi_weights(costs, temperature=1.0)
    torch.testing.assert_close(w, torch.tensor([1 / (1 + math.exp(-1)), math.exp(-1) / (1 + math.exp(-1)), 0.0]))
    controls = torch.arange(6.0).reshape(1, 3, 2)  # [H=1, K=3, nu=2]
    torch.testing.assert_close(weighted_controls(w, controls), (w[:, None] * controls[0]).sum(0, keepdim=True))


def test_warm_start_is_the_optimum_shifted_by_one_step():
    cfg = effort_only(samples=16, horizon=5)
    planner = GrfMppi(cfg)
    plan = planner.step(torch.zeros(2, 3, 4), context(2))
    expected = torch.cat((plan.controls[:, :, 1:], plan.controls[:, :, -1:]), dim=2)
    torch.testing.assert_close(planner.nominal, expected)
    torch.testing.assert_close(shift_nominal(plan.controls), expected)
    # the next cycle samples around it: with zero perturbation the candidates are the nominal itself
    again = planner.optimise(torch.zeros(2, 3, 4), context(2), planner.nominal.unsqueeze(3).expand(-1, -1, -1, 4, -1))
    torch.testing.assert_close(again.controls, expected)


def test_seeded_sampler_reproduces_and_differs_by_seed():
    state = torch.zeros(1, 2, 4)
    a = GrfMppi(effort_only(samples=32, seed=7)).step(state, context())
    b = GrfMppi(effort_only(samples=32, seed=7)).step(state, context())
    c = GrfMppi(effort_only(samples=32, seed=8)).step(state, context())
    torch.testing.assert_close(a.controls, b.controls, rtol=0, atol=0)
    assert not torch.equal(a.controls, c.controls)


def test_dead_agents_get_zero_control_and_a_standing_plan():
    planner = GrfMppi(effort_only(samples=16, horizon=4))
    state = torch.tensor([[[0.0, 0.0, 0.5, 0.0], [1.0, 1.0, 0.0, 0.0]]])
    ctx = PlanningContext(pattern=Circle((0.0, 0.0), 1.0), occupants=state[..., :2], alive=torch.tensor([[True, False]]))
    plan = planner.step(state, ctx)
    assert plan.control.shape == (1, 2, 2) and plan.trajectory.shape == (1, 2, 5, 2)
    assert torch.all(plan.controls[0, 1] == 0)
    torch.testing.assert_close(plan.trajectory[0, 1], torch.tensor([[1.0, 1.0]]).expand(5, 2))


def test_retune_changes_the_gains_the_next_cycle_scores_with_and_keeps_the_warm_start():
    cfg = effort_only(samples=3, horizon=2, temperature=0.5)
    u = torch.tensor([[[1.0, 0.0], [0.0, 2.0], [0.0, 0.0]], [[0.0, 1.0], [1.0, 1.0], [2.0, 0.0]]]).reshape(1, 1, 2, 3, 2)
    planner = GrfMppi(cfg)
    planner.step(torch.zeros(1, 1, 4), context())
    kept = planner.nominal.clone()
    heavier = cfg.with_gains({"control_effort": {"weight": 20 * cfg.control_effort.weight}})
    planner.retune(heavier)
    torch.testing.assert_close(planner.nominal, kept)
    retuned = planner.optimise(torch.zeros(1, 1, 4), context(), u)
    torch.testing.assert_close(retuned.cost, GrfMppi(heavier).optimise(torch.zeros(1, 1, 4), context(), u).cost)
    assert retuned.cost.item() > GrfMppi(cfg).optimise(torch.zeros(1, 1, 4), context(), u).cost.item()


def test_retune_refuses_anything_but_the_energy_gains():
    planner = GrfMppi(effort_only(samples=8, horizon=4))
    for changed in (effort_only(samples=8, horizon=5), effort_only(samples=16, horizon=4),
                    effort_only(samples=8, horizon=4, temperature=1.0)):
        with pytest.raises(ValueError, match="only the energy gains"):
            planner.retune(changed)
