"""Chance-constrained collision potential (paper eq:Deterministic_equivalent, eq:psi_chance).

For an entity at N(p_o, Sigma_o) and the direction a = (p_o - p_i) / |p_o - p_i|, the chance
constraint Pr(collision) <= alpha becomes the deterministic margin
    d_safe = r_ref + erfinv(1 - 2 alpha) sqrt(2 a^T Sigma_o a),
and the potential is the barrier kappa_cc (d_safe - d)^2 wherever d = |p_i - p_o| < d_safe.
Planner section: `collision: {potential: cc, alpha: 0.05, kappa_cc: ..., margin: ...}`.
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import partial
from typing import TYPE_CHECKING

import torch
from torch import Tensor

from groundstation.planner.energies.risk_pairs import collision_energy, largest_std, planar_norm
from groundstation.planner.typed_mapping import check_settings, non_negative, one_of, setting

if TYPE_CHECKING:
    from groundstation.planner.config import PlannerConfig
    from groundstation.planner.context import PlanningContext
    from groundstation.planner.rollout import Rollout


def _probability(value: float) -> str | None:
    return None if 0 < value < 1 else f"expected a probability in (0, 1), found {value!r}"


@dataclass(frozen=True)
class ChanceConstraintCollision:
    """Gains of the chance-constraint potential (eq:psi_chance); r_ref = r_agent + r_entity + margin."""

    potential: str = setting("cc", "name of this pairwise collision potential", one_of("cc"))
    alpha: float = setting(0.05, "alpha: allowed collision probability per entity and step (eq:chance_constraint)", _probability)
    kappa_cc: float = setting(200.0, "kappa_cc: weight of (d_safe - d)^2 (per m^2)", non_negative)
    margin: float = setting(0.25, "r_ref - (r_agent + r_entity): clearance added to the bodies (m)", non_negative)

    def __post_init__(self) -> None:
        check_settings(self)


def _erfinv(alpha: float, like: Tensor) -> Tensor:
    return torch.special.erfinv(torch.tensor(1.0 - 2.0 * alpha, dtype=like.dtype, device=like.device))


def chance_constraint_safe_distance(offset: Tensor, cov: Tensor | None, r_ref: Tensor | float, alpha: float) -> Tensor:
    """d_safe [...] (m) for offsets p_o - p_i [..., 2] (m) and entity covariances cov [..., 2, 2] (m^2).

    alpha: allowed collision probability in (0, 1). cov None means a known position: d_safe = r_ref.
    """
    r = torch.as_tensor(r_ref, dtype=offset.dtype, device=offset.device)
    if cov is None:
        return r.expand(offset.shape[:-1])
    ox, oy = offset[..., 0], offset[..., 1]
    # a^T Sigma a with a = offset / |offset|, written out: a broadcast einsum is several times slower on CPU
    quad = ox * ox * cov[..., 0, 0] + 2 * ox * oy * cov[..., 0, 1] + oy * oy * cov[..., 1, 1]
    spread = (quad / (ox * ox + oy * oy).clamp_min(1e-18)).clamp_min(0)
    return r + _erfinv(alpha, offset) * torch.sqrt(2.0 * spread)


def chance_constraint_influence(cov: Tensor | None, r_ref: Tensor, alpha: float) -> Tensor:
    """Upper bound (m) on d_safe over all directions, [..., H] (or r_ref itself without cov): beyond it psi = 0."""
    if cov is None:
        return r_ref
    return r_ref + _erfinv(alpha, r_ref).clamp_min(0) * (2.0**0.5) * largest_std(cov)


def barrier_cost(positions: Tensor, mean: Tensor, cov: Tensor | None, r_ref: Tensor, *, alpha: float, kappa: float) -> Tensor:
    """psi^CC per pair, rollout and step (paper eq:psi_chance); with cov None the plain distance barrier.

    positions: [P, T, K, 2] agent rollouts (m); mean: [P, T, 2] entity means; cov: [P, T, 2, 2] or None;
    r_ref: [P] (m). Returns [P, T, K].
    """
    offset = mean.unsqueeze(2) - positions
    d = planar_norm(offset)
    d_safe = chance_constraint_safe_distance(offset, None if cov is None else cov.unsqueeze(2), r_ref[:, None, None], alpha)
    return kappa * torch.clamp_min(d_safe - d, 0.0) ** 2


def energy(rollout: Rollout, context: PlanningContext, cfg: PlannerConfig, *, cull: bool = True) -> Tensor:
    """psi^CC summed over neighbours and obstacles (eq:psi_obstacle) -> [B, N, K, H]."""
    g: ChanceConstraintCollision = cfg.collision  # type: ignore[assignment]
    return collision_energy(
        rollout,
        context,
        cfg,
        partial(barrier_cost, alpha=g.alpha, kappa=g.kappa_cc),
        partial(chance_constraint_influence, alpha=g.alpha),
        cull=cull,
    )
