"""Culling and pair-wise evaluation shared by the collision-risk potentials (paper eq:psi_obstacle).

Each agent i sees J entities o (neighbours and obstacles), each a predicted position distribution
N(mean_t, Sigma_t) over the horizon. A potential is zero wherever the agent is farther from the
entity's mean than the potential's influence radius, so an entity that no rollout of agent i can
come near cannot contribute: such (agent, entity) pairs are dropped before any per-rollout work,
and the rest are evaluated as a flat list of pairs whose costs are scattered back per agent.
Culling is exact: it uses the actual rollouts' extent, not a guess of the reachable set.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import TYPE_CHECKING

import torch
from torch import Tensor

if TYPE_CHECKING:
    from groundstation.planner.config import PlannerConfig
    from groundstation.planner.context import PlanningContext
    from groundstation.planner.rollout import Rollout

# pair_cost(positions [P, T, K, 2], mean [P, T, 2], cov [P, T, 2, 2] | None, r_ref [P]) -> cost [P, T, K]
PairCost = Callable[[Tensor, Tensor, "Tensor | None", Tensor], Tensor]


def rollout_extent(positions: Tensor) -> tuple[Tensor, Tensor]:
    """Centre [..., T, 2] (mean over rollouts) and radius [..., T] of the ball holding every rollout.

    positions: [..., T, K, 2] rollout positions (m), time-major like the planner's rollouts.
    """
    centre = positions.mean(dim=-2)
    radius = planar_norm(positions - centre.unsqueeze(-2)).amax(dim=-1)
    return centre, radius


def relevant_pairs(positions: Tensor, mean: Tensor, valid: Tensor, influence: Tensor) -> tuple[Tensor, Tensor]:
    """Indices of the (agent, entity) pairs that can contribute.

    positions: [A, T, K, 2] rollouts of A agents (flattened batch); mean: [A, J, T, 2] entity means;
    valid: [A, J] bool; influence: [A, J, T] radius (m) around the mean outside which the cost is zero.
    Returns (agent index [P], entity index [P]).
    """
    centre, radius = rollout_extent(positions)
    gap = planar_norm(mean - centre.unsqueeze(-3)) - radius.unsqueeze(-2)
    near = (gap < influence).any(dim=-1) & valid
    return near.nonzero(as_tuple=True)


def pairwise_energy(
    positions: Tensor,
    mean: Tensor,
    cov: Tensor | None,
    valid: Tensor,
    r_ref: Tensor | float,
    pair_cost: PairCost,
    influence: Tensor,
    *,
    cull: bool = True,
) -> Tensor:
    """Sum over entities of a pair potential, per rollout and step (paper eq:psi_obstacle).

    positions: [..., T, K, 2] rollouts (m, time-major); mean: [..., J, T, 2]; cov: [..., J, T, 2, 2] or None;
    valid: [..., J] bool; r_ref: reference radius (m), a float or [..., J]; influence: [..., J, T] (m).
    cull=False evaluates every valid pair (the reference the culled result must equal).
    Returns [..., T, K].
    """
    lead = positions.shape[:-3]
    t, k = positions.shape[-3], positions.shape[-2]
    j = mean.shape[-3]
    pos = positions.reshape(-1, t, k, 2)
    mu = mean.reshape(-1, j, t, 2)
    ok = valid.reshape(-1, j)
    r = torch.as_tensor(r_ref, dtype=positions.dtype, device=positions.device).expand(*lead, j).reshape(-1, j)
    if cull:
        a_idx, e_idx = relevant_pairs(pos, mu, ok, influence.expand(*lead, j, t).reshape(-1, j, t))
    else:
        a_idx, e_idx = ok.nonzero(as_tuple=True)
    if a_idx.numel() == 0:
        return positions.new_zeros(*lead, t, k)
    sigma = cov.reshape(-1, j, t, 2, 2)[a_idx, e_idx] if cov is not None else None
    cost = pair_cost(pos[a_idx], mu[a_idx, e_idx], sigma, r[a_idx, e_idx])
    # pairs come agent by agent (nonzero is row-major): a segment sum, several times faster than index_add_ on CPU
    out = torch.segment_reduce(cost, "sum", lengths=torch.bincount(a_idx, minlength=pos.shape[0]))
    return out.reshape(*lead, t, k)


def planar_norm(v: Tensor) -> Tensor:
    """|v| [...] of planar vectors v [..., 2] (m); hypot is several times faster than vector_norm on CPU."""
    return torch.hypot(v[..., 0], v[..., 1])


def cholesky_2x2(cov: Tensor) -> Tensor:
    """Lower Cholesky factor [..., 2, 2] of covariances cov [..., 2, 2], tolerant of singular ones (m)."""
    a = cov[..., 0, 0].clamp_min(0)
    l00 = a.sqrt()
    l10 = torch.where(l00 > 0, cov[..., 1, 0] / l00.clamp_min(1e-12), torch.zeros_like(l00))
    l11 = (cov[..., 1, 1] - l10**2).clamp_min(0).sqrt()
    zero = torch.zeros_like(l00)
    return torch.stack((torch.stack((l00, zero), -1), torch.stack((l10, l11), -1)), -2)


def largest_std(cov: Tensor) -> Tensor:
    """sqrt of the largest eigenvalue of cov [..., 2, 2] -> [...] (m): the widest spread in any direction."""
    a, b, c = cov[..., 0, 0], cov[..., 0, 1], cov[..., 1, 1]
    lam = 0.5 * (a + c) + torch.sqrt((0.5 * (a - c)) ** 2 + b**2)
    return lam.clamp_min(0).sqrt()


# influence(cov [..., J, H, 2, 2] | None, r_ref [..., J, 1]) -> [..., J, H] radius (m) beyond which a pair costs nothing
Influence = Callable[["Tensor | None", Tensor], Tensor]


def collision_energy(
    rollout: Rollout,
    context: PlanningContext,
    cfg: PlannerConfig,
    pair_cost: PairCost,
    influence: Influence,
    *,
    use_covariance: bool = True,
    cull: bool = True,
) -> Tensor:
    """A pair potential summed over neighbours and obstacles (eq:psi_obstacle) -> [B, N, K, H] at steps 1..H.

    r_ref = agent_radius + entity radius + cfg.collision.margin; use_covariance False drops the covariances.
    """
    p = rollout.step_positions  # [B, N, H, K, 2], time-major
    b, n, h = p.shape[:3]
    total = p.new_zeros(p.shape[:-1])
    for e in context.collision_entities:
        j = e.count
        mean = e.mean[..., 1:, :].to(p).expand(b, n, j, h, 2)
        cov = None
        if use_covariance and e.cov is not None:
            cov = e.cov[..., 1:, :, :].to(p).expand(b, n, j, h, 2, 2)
        r_ref = (cfg.agent_radius + cfg.collision.margin + e.radius.to(p)).expand(b, n, j)
        valid = e.valid.expand(b, n, j)
        reach = influence(cov, r_ref.unsqueeze(-1)).expand(b, n, j, h)
        total = total + pairwise_energy(p, mean, cov, valid, r_ref, pair_cost, reach, cull=cull)
    return total.transpose(-1, -2)  # the energies' layout [B, N, K, H], a view of time-major memory
