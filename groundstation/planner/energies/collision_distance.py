"""Distance-based pairwise collision potential (the paper's baseline; eq:psi_obstacle with
eq:psi_chance's barrier at zero covariance).

For every entity e (a neighbour's shared plan or an obstacle track) at the same step t:
psi = sum_e gain (d_safe - d)^2 over the entities with d < d_safe, plus crash_penalty at a step
where the agent overlaps some entity (d < r_agent + r_e), with d = |p_i,t - mean_e,t| and
d_safe = r_agent + r_e + margin. Covariances are ignored.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING

import torch
from torch import Tensor

from groundstation.planner.context import Entities, PlanningContext
from groundstation.planner.geometry import entity_steps, reduce_step_distances
from groundstation.planner.rollout import Rollout
from groundstation.planner.typed_mapping import check_settings, non_negative, one_of, setting

if TYPE_CHECKING:
    from groundstation.planner.config import PlannerConfig


@dataclass(frozen=True)
class DistanceCollision:
    """Gains of the distance potential (planner section `collision: {potential: distance, ...}`)."""

    potential: str = setting("distance", "name of this pairwise collision potential", one_of("distance"))
    gain: float = setting(200.0, "weight of (d_safe - d)^2 (per m^2)", non_negative)
    margin: float = setting(0.25, "d_safe - (r_agent + r_entity): clearance the potential keeps (m)", non_negative)
    crash_penalty: float = setting(1000.0, "added at each step where the bodies overlap, d < r_agent + r_entity", non_negative)

    def __post_init__(self) -> None:
        check_settings(self)


FAR = 1.0e6  # metres: where invalid entities are put, so that they cost nothing without a mask pass


def pairwise(rollout: Rollout, entities: Entities, cfg: PlannerConfig) -> Tensor:
    """One entity set: rollout [B, N, H, K, 2] at steps 1..H, entities [B, N or 1, J, H+1, 2] -> [B, N, H, K]."""
    g: DistanceCollision = cfg.collision  # type: ignore[assignment]
    q = entity_steps(entities, rollout.step_positions)  # [B, N|1, H, J, 2]
    q = torch.where(entities.valid[:, :, None, :, None], q, FAR)
    d_safe = (cfg.agent_radius + g.margin + entities.radius)[:, :, None, None, :]

    def potential(d: Tensor, d_safe: Tensor) -> Tensor:
        # in place: short = min(d - d_safe, 0), so short^2 = max(0, d_safe - d)^2
        short = d.sub_(d_safe).clamp_max_(0.0)
        barrier = torch.linalg.vector_norm(short, dim=-1).square_()
        overlap = short.amin(dim=-1) < -g.margin  # some entity closer than r_agent + r_entity
        return barrier.mul_(g.gain).add_(overlap, alpha=g.crash_penalty)

    return reduce_step_distances(rollout, q, d_safe, potential)


def energy(rollout: Rollout, context: PlanningContext, cfg: PlannerConfig) -> Tensor:
    """Sum over neighbours and obstacles (eq:psi_obstacle) -> [B, N, K, H]."""
    total = rollout.step_positions.new_zeros(rollout.step_positions.shape[:-1])
    for entities in context.collision_entities:
        total = total + pairwise(rollout, entities, cfg)
    return total.transpose(2, 3)
