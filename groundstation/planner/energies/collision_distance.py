"""Distance-based pairwise collision potential (the paper's baseline; eq:psi_obstacle with
eq:psi_chance's barrier at zero covariance).

For every entity e (a neighbour's shared plan or an obstacle track) at the same step t:
psi = gain (d_safe - d)^2 for d < d_safe, plus crash_penalty when d < r_agent + r_e,
with d = |p_i,t - mean_e,t| and d_safe = r_agent + r_e + margin. Covariances are ignored.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING

from torch import Tensor

from groundstation.planner.context import Entities, PlanningContext
from groundstation.planner.geometry import entity_steps, step_distances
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
    crash_penalty: float = setting(1000.0, "added while the bodies overlap, d < r_agent + r_entity", non_negative)

    def __post_init__(self) -> None:
        check_settings(self)


def pairwise(rollout: Rollout, entities: Entities, cfg: PlannerConfig) -> Tensor:
    """One entity set: rollout [B, N, H, K, 2] at steps 1..H, entities [B, N or 1, J, H+1, 2] -> [B, N, H, K]."""
    g: DistanceCollision = cfg.collision  # type: ignore[assignment]
    d = step_distances(rollout, entity_steps(entities, rollout.step_positions))  # [B, N, H, K, J]
    contact = (cfg.agent_radius + entities.radius.to(d))[:, :, None, None, :]
    valid = entities.valid[:, :, None, None, :]
    crashes = ((d < contact) & valid).sum(dim=-1)
    # in place: d is not needed once the crashes are counted, and the block is the term's largest
    barrier = d.neg_().add_(contact + g.margin).clamp_min_(0.0).square_().mul_(valid).sum(dim=-1)
    return g.gain * barrier + g.crash_penalty * crashes


def energy(rollout: Rollout, context: PlanningContext, cfg: PlannerConfig) -> Tensor:
    """Sum over neighbours and obstacles (eq:psi_obstacle) -> [B, N, K, H]."""
    total = rollout.step_positions.new_zeros(rollout.step_positions.shape[:-1])
    for entities in context.collision_entities:
        total = total + pairwise(rollout, entities, cfg)
    return total.transpose(2, 3)
