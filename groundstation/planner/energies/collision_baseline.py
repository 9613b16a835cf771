"""Baseline collision potential: distance to where each entity is now (paper's Baseline MPPI).

No trajectory prediction and no uncertainty: every rollout step is compared with the entity's
current position (step 0 of its entity path, for obstacles the latest measurement when the
caller feeds raw measurements), with the barrier kappa (r_ref - d)^2 for d < r_ref: eq:psi_chance
at zero covariance. Planner section: `collision: {potential: baseline, kappa: ..., margin: ...}`.
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import partial
from typing import TYPE_CHECKING

from torch import Tensor

from groundstation.planner.energies.chance_constraint import barrier_cost
from groundstation.planner.energies.risk_pairs import collision_energy
from groundstation.planner.typed_mapping import check_settings, non_negative, one_of, setting

if TYPE_CHECKING:
    from groundstation.planner.config import PlannerConfig
    from groundstation.planner.context import PlanningContext
    from groundstation.planner.rollout import Rollout


@dataclass(frozen=True)
class BaselineCollision:
    """Gains of the baseline potential; r_ref = r_agent + r_entity + margin."""

    potential: str = setting("baseline", "name of this pairwise collision potential", one_of("baseline"))
    kappa: float = setting(200.0, "weight of (r_ref - d)^2 (per m^2)", non_negative)
    margin: float = setting(0.25, "r_ref - (r_agent + r_entity): clearance added to the bodies (m)", non_negative)

    def __post_init__(self) -> None:
        check_settings(self)


def _reach(cov: Tensor | None, r_ref: Tensor) -> Tensor:
    return r_ref


def energy(rollout: Rollout, context: PlanningContext, cfg: PlannerConfig) -> Tensor:
    """Distance barrier to every entity's current position, summed (eq:psi_obstacle) -> [B, N, K, H]."""
    g: BaselineCollision = cfg.collision  # type: ignore[assignment]
    # alpha is irrelevant without covariance: d_safe = r_ref
    cost = partial(barrier_cost, alpha=0.5, kappa=g.kappa)
    return collision_energy(rollout, context, cfg, cost, _reach, hold_current=True, use_covariance=False)
