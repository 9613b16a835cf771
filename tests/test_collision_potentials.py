"""Risk potentials (paper eq:psi_chance, eq:cvar_mc, eq:psi_cvar) and their exact entity culling."""

from __future__ import annotations

import math
from statistics import NormalDist

import pytest
import torch
from scipy import integrate, stats

from groundstation.planner import Entities, PlannerConfig, PlanningContext, rollout
from groundstation.planner.energies import COLLISION_POTENTIALS, chance_constraint, collision_baseline, cvar
from groundstation.planner.energies.risk_pairs import relevant_pairs

F64 = torch.float64


def test_chance_constraint_margin_is_the_closed_form() -> None:
    cov = torch.tensor([[0.09, 0.03], [0.03, 0.04]], dtype=F64)
    agent = torch.tensor([0.0, 0.0], dtype=F64)
    entity = torch.tensor([3.0, 4.0], dtype=F64)  # a = (0.6, 0.8)
    a_sigma_a = 0.36 * 0.09 + 2 * 0.48 * 0.03 + 0.64 * 0.04  # = 0.0868
    r_ref, alpha = 0.65, 0.05
    # erfinv(1 - 2 alpha) sqrt(2 s^2) = Phi^-1(1 - alpha) s
    expected = r_ref + NormalDist().inv_cdf(1 - alpha) * math.sqrt(a_sigma_a)
    d_safe = chance_constraint.chance_constraint_safe_distance(entity - agent, cov, r_ref, alpha)
    assert float(d_safe) == pytest.approx(expected, abs=1e-12)

    # the barrier kappa (d_safe - d)^2 inside d_safe, zero outside: agents at d = 0.5, 0.9, 5 along -a from the mean
    d = torch.tensor([0.5, 0.9, 5.0], dtype=F64)
    agents = (-d[:, None] * torch.tensor([0.6, 0.8], dtype=F64)).view(1, 1, 3, 2)  # [P=1, T=1, K=3, 2]
    mean = torch.zeros(1, 1, 2, dtype=F64)
    cost = chance_constraint.barrier_cost(agents, mean, cov.view(1, 1, 2, 2), torch.tensor([r_ref], dtype=F64), alpha=alpha, kappa=200.0)
    torch.testing.assert_close(cost[0, 0], 200.0 * (expected - d).clamp_min(0) ** 2, atol=1e-9, rtol=0)
    assert cost[0, 0, 1] > 0 and cost[0, 0, 2] == 0


def test_cvar_of_a_hand_made_sample_set_is_the_sorted_tail_mean() -> None:
    costs = torch.tensor([5.0, 0.0, 3.0, 9.0, 1.0, 7.0, 2.0, 8.0, 4.0, 6.0])
    assert float(cvar.cvar_of_costs(costs, 0.7)) == pytest.approx((9 + 8 + 7) / 3)
    assert float(cvar.cvar_of_costs(costs, 0.1)) == pytest.approx(45 / 9)
    assert float(cvar.cvar_of_costs(costs, 0.95)) == 9.0
    assert cvar.tail_count(10, 0.7) == 3 and cvar.tail_count(32, 0.9) == 4 and cvar.tail_count(20, 0.9) == 2


def test_cvar_of_many_samples_of_an_isotropic_gaussian_approaches_the_integral() -> None:
    sigma, d, r_ref, k1, k2 = 0.3, 0.7, 0.8, 20.0, 200.0

    def cost_at(distance: float) -> float:
        v = max(r_ref - distance, 0.0)
        return k1 * v + k2 * v * v

    rice = stats.rice(b=d / sigma, scale=sigma)  # distance from the agent to N(mean, sigma^2 I) at distance d
    draws = cvar.standard_normal_draws(200_000, seed=11, dtype=F64, device="cpu")
    pos = torch.tensor([d, 0.0], dtype=F64).view(1, 1, 1, 2)
    mean = torch.zeros(1, 1, 2, dtype=F64)
    cov = (torch.eye(2, dtype=F64) * sigma**2).view(1, 1, 2, 2)
    for alpha in (0.5, 0.9):
        # the cost falls with distance: the worst (1 - alpha) of the costs are the nearest (1 - alpha) of the distances
        exact = integrate.quad(lambda w: cost_at(rice.ppf(w)), 0.0, 1.0 - alpha, limit=200)[0] / (1.0 - alpha)
        mc = cvar.cvar_cost(pos, mean, cov, torch.tensor([r_ref], dtype=F64), draws=draws, alpha=alpha, kappa_1=k1, kappa_2=k2, kappa_cvar=1.0)
        assert float(mc) == pytest.approx(exact, rel=0.01)


def _scene() -> tuple[object, PlanningContext]:
    """3 trials x 4 agents, 40 rollouts each; neighbours near and far, some invalid; shared obstacles."""
    g = torch.Generator().manual_seed(5)
    cfg = PlannerConfig.from_mapping({"samples": 40, "horizon": 15})
    b, n, j, o, h = 3, 4, 5, 6, cfg.horizon
    start = torch.rand(b, n, 2, generator=g) * 6
    state = torch.cat((start, torch.randn(b, n, 2, generator=g)), dim=-1)
    controls = torch.randn(b, n, h, cfg.samples, 2, generator=g) * 1.5
    samples = rollout(cfg.dynamics, state, controls, cfg.dt)
    steps = torch.arange(h + 1).view(1, 1, 1, h + 1, 1) * 0.1

    def paths(lead: tuple[int, ...], spread: float) -> torch.Tensor:
        p0 = torch.rand(*lead, 1, 2, generator=g) * spread - spread / 3
        v = torch.randn(*lead, 1, 2, generator=g)
        return p0 + v * steps.view(*([1] * len(lead)), h + 1, 1)

    def covs(lead: tuple[int, ...]) -> torch.Tensor:
        a = torch.randn(*lead, h + 1, 2, 2, generator=g) * 0.2
        return a @ a.mT + 0.01 * torch.eye(2)

    nb = Entities(mean=paths((b, n, j), 30.0), valid=torch.rand(b, n, j, generator=g) > 0.2,
                  radius=torch.full((b, n, j), 0.2), cov=covs((b, n, j)))
    obs = Entities.shared(paths((b, o), 30.0)[:, :, : h + 1], torch.rand(b, o, generator=g) * 0.3 + 0.3, cov=covs((b, o)))
    return samples, PlanningContext(pattern=None, occupants=start, neighbours=nb, obstacles=obs)  # type: ignore[arg-type]


@pytest.mark.parametrize("name", ["cvar", "cc", "baseline"])
def test_culling_far_entities_does_not_change_the_energy(name: str) -> None:
    samples, context = _scene()
    cfg = PlannerConfig.from_mapping({"samples": 40, "horizon": 15, "collision": {"potential": name}})
    module = {"cvar": cvar, "cc": chance_constraint, "baseline": collision_baseline}[name]
    culled = module.energy(samples, context, cfg)
    full = module.energy(samples, context, cfg, cull=False)
    assert COLLISION_POTENTIALS[name].energy is module.energy
    assert full.abs().sum() > 0
    torch.testing.assert_close(culled, full, atol=1e-5, rtol=1e-6)
    # the scene is one where culling has something to drop
    nb = context.neighbours
    pos = samples.step_positions.reshape(-1, *samples.step_positions.shape[2:])
    a, _ = relevant_pairs(pos, nb.mean[..., 1:, :].reshape(-1, nb.count, 15, 2), nb.valid.reshape(-1, nb.count),
                          torch.full((pos.shape[0], nb.count, 15), 1.5))
    assert 0 < a.numel() < int(nb.valid.sum())


def test_cvar_sees_the_covariance_and_the_baseline_does_not() -> None:
    samples, context = _scene()
    wide = Entities(mean=context.neighbours.mean, valid=context.neighbours.valid, radius=context.neighbours.radius,
                    cov=context.neighbours.cov * 4)
    wider = PlanningContext(pattern=None, occupants=context.occupants, neighbours=wide, obstacles=context.obstacles)  # type: ignore[arg-type]
    for name, module in (("cvar", cvar), ("cc", chance_constraint), ("baseline", collision_baseline)):
        cfg = PlannerConfig.from_mapping({"samples": 40, "collision": {"potential": name}})
        base, more = module.energy(samples, context, cfg), module.energy(samples, wider, cfg)
        if name == "baseline":
            torch.testing.assert_close(base, more)
        else:
            assert more.sum() > base.sum()
