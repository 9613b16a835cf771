"""CVaR collision potential (paper eq:cvar_def, eq:cvar_mc, eq:psi_cvar).

The entity's position is sampled N_s times from N(mean, Sigma); each sample k has the violation
V_k = r_ref - |p_i - p_o^(k)| and the cost c_k = kappa_1 V_k + kappa_2 V_k^2 where V_k > 0 (else 0).
CVaR_alpha is the mean of the ceil(N_s (1 - alpha)) largest costs, and psi = kappa_cvar CVaR_alpha.

The samples use common random numbers: one fixed set of standard-normal draws z_k, mapped to every
entity by its own Cholesky factor, p_o^(k) = mean + L z_k. Every rollout of an agent therefore sees
the same obstacle scenarios, so cost differences between rollouts come from the rollouts, not from
sampling noise, and MPPI's weights stay meaningful.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from functools import partial
from typing import TYPE_CHECKING

import torch
from torch import Tensor

from groundstation.planner.energies.risk_pairs import cholesky_2x2, collision_energy, planar_norm
from groundstation.planner.typed_mapping import check_settings, non_negative, one_of, positive, setting

if TYPE_CHECKING:
    from groundstation.planner.config import PlannerConfig
    from groundstation.planner.context import PlanningContext
    from groundstation.planner.rollout import Rollout

def _confidence(value: float) -> str | None:
    return None if 0 < value < 1 else f"expected a confidence level in (0, 1), found {value!r}"


@dataclass(frozen=True)
class CvarCollision:
    """Gains of the CVaR potential (eq:psi_cvar); r_ref = r_agent + r_entity + margin.

    Planner section: `collision: {potential: cvar, alpha: 0.9, samples: 32, ...}`.
    """

    potential: str = setting("cvar", "name of this pairwise collision potential", one_of("cvar"))
    alpha: float = setting(0.9, "alpha: CVaR confidence level; the worst (1 - alpha) of the samples count (eq:cvar_def)", _confidence)
    samples: int = setting(32, "N_s: entity positions sampled per entity and step (eq:cvar_mc)", positive)
    kappa_1: float = setting(20.0, "kappa_1: linear weight of the violation V (per m)", non_negative)
    kappa_2: float = setting(200.0, "kappa_2: quadratic weight of V (per m^2)", non_negative)
    kappa_cvar: float = setting(1.0, "kappa_cvar: scale of CVaR_alpha in the energy", non_negative)
    margin: float = setting(0.25, "r_ref - (r_agent + r_entity): clearance added to the bodies (m)", non_negative)

    def __post_init__(self) -> None:
        check_settings(self)


# candidate (rollout, step) points evaluated at once: bounds memory to about this many x N_s floats
_CHUNK = 1 << 18


def tail_count(samples: int, alpha: float) -> int:
    """ceil(N_s (1 - alpha)), at least 1 (rounded first so that 10 x (1 - 0.7) is 3, not 4)."""
    return max(1, math.ceil(round(samples * (1.0 - alpha), 9)))


def cvar_of_costs(costs: Tensor, alpha: float) -> Tensor:
    """CVaR_alpha of sampled costs [..., N_s] -> [...]: mean of the ceil(N_s (1 - alpha)) largest (eq:cvar_mc)."""
    return costs.topk(tail_count(costs.shape[-1], alpha), dim=-1).values.mean(dim=-1)


def violation_cost(violation: Tensor, kappa_1: float, kappa_2: float) -> Tensor:
    """c = kappa_1 V + kappa_2 V^2 where V > 0, else 0 (paper, CVaR sample cost); V in metres."""
    v = violation.clamp_min(0.0)
    return v * (kappa_1 + kappa_2 * v)


def standard_normal_draws(samples: int, *, seed: int, dtype: torch.dtype, device: torch.device | str | None) -> Tensor:
    """The fixed draws z [N_s, 2] of the common random numbers (seeded on the CPU so every device agrees)."""
    g = torch.Generator().manual_seed(seed)
    return torch.randn(samples, 2, generator=g, dtype=torch.float64).to(dtype=dtype, device=device)


def entity_spread(cov: Tensor, draws: Tensor) -> Tensor:
    """max_k |L z_k| [...] (m): how far the farthest sample lies from the mean, cov [..., 2, 2]."""
    return planar_norm(torch.einsum("...ij,sj->...si", cholesky_2x2(cov), draws)).amax(dim=-1)


def entity_samples(mean: Tensor, cov: Tensor | None, draws: Tensor) -> Tensor:
    """p_o^(k) = mean + L z_k: samples [..., N_s, 2] (m) of entities mean [..., 2], cov [..., 2, 2]."""
    if cov is None:
        return mean.unsqueeze(-2).expand(*mean.shape[:-1], draws.shape[0], 2)
    # contiguous: einsum returns a transposed layout that makes later per-point gathers slow
    return (mean.unsqueeze(-2) + torch.einsum("...ij,sj->...si", cholesky_2x2(cov), draws)).contiguous()


def cvar_influence(cov: Tensor | None, r_ref: Tensor, draws: Tensor) -> Tensor:
    """Radius (m) around the mean beyond which every sample's violation, hence psi, is zero: [..., H] (or r_ref)."""
    return r_ref if cov is None else r_ref + entity_spread(cov, draws)


def cvar_cost(
    positions: Tensor,
    mean: Tensor,
    cov: Tensor | None,
    r_ref: Tensor,
    *,
    draws: Tensor,
    alpha: float,
    kappa_1: float,
    kappa_2: float,
    kappa_cvar: float,
) -> Tensor:
    """psi^CVaR per pair, rollout and step (paper eq:psi_cvar).

    positions: [P, T, K, 2] agent rollouts (m); mean: [P, T, 2]; cov: [P, T, 2, 2] or None; r_ref: [P] (m);
    draws: [N_s, 2] fixed standard normals. Returns [P, T, K].

    Only (rollout, step) points within r_ref + the largest sample offset of the mean can have a
    non-zero cost, so the sample-level work is done for those points alone. The sample cost is
    non-increasing in the distance, so the ceil(N_s (1 - alpha)) largest costs are those of the
    nearest samples: the tail is selected on distances and only its costs are computed.
    """
    p, t, k = positions.shape[:3]
    samples = entity_samples(mean, cov, draws)  # [P, T, N_s, 2]
    reach = r_ref[:, None] + planar_norm(samples - mean.unsqueeze(-2)).amax(dim=-1)  # [P, T]
    near = planar_norm(positions - mean.unsqueeze(2)) < reach.unsqueeze(2)  # [P, T, K]
    out = positions.new_zeros(p * t * k)
    points = near.view(-1).nonzero().squeeze(-1)  # flat (pair, step, rollout) indices
    if points.numel() == 0:
        return out.view(p, t, k)
    sx, sy = (samples[..., c].reshape(p * t, -1) for c in (0, 1))  # [P*T, N_s] each, contiguous
    px, py = (positions[..., c].reshape(-1) for c in (0, 1))
    r_pt = r_ref.repeat_interleave(t)  # [P*T]
    tail = tail_count(draws.shape[0], alpha)
    for s in range(0, points.numel(), _CHUNK):
        idx = points[s : s + _CHUNK]
        pt = idx // k
        gap = torch.hypot(sx.index_select(0, pt) - px.index_select(0, idx).unsqueeze(-1), sy.index_select(0, pt) - py.index_select(0, idx).unsqueeze(-1))
        nearest = gap.topk(tail, dim=-1, largest=False).values  # [M, tail]
        costs = violation_cost(r_pt.index_select(0, pt).unsqueeze(-1) - nearest, kappa_1, kappa_2)
        out.index_copy_(0, idx, kappa_cvar * costs.mean(dim=-1))
    return out.view(p, t, k)


def energy(rollout: Rollout, context: PlanningContext, cfg: PlannerConfig, *, cull: bool = True) -> Tensor:
    """psi^CVaR summed over neighbours and obstacles (eq:psi_obstacle) -> [B, N, K, H]."""
    g: CvarCollision = cfg.collision  # type: ignore[assignment]
    p = rollout.step_positions
    draws = standard_normal_draws(g.samples, seed=cfg.seed, dtype=p.dtype, device=p.device)
    cost = partial(cvar_cost, draws=draws, alpha=g.alpha, kappa_1=g.kappa_1, kappa_2=g.kappa_2, kappa_cvar=g.kappa_cvar)
    return collision_energy(rollout, context, cfg, cost, partial(cvar_influence, draws=draws), cull=cull)
