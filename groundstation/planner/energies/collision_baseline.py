"""Baseline collision potential: distance only, no uncertainty (the paper's Baseline MPPI).

The barrier kappa (r_ref - d)^2 for d < r_ref to each entity path as given, covariances ignored:
eq:psi_chance at zero covariance. "No prediction" is a property of what the baseline is fed: an
obstacle is given as its latest measured position held over the horizon (see
experiments.collision_scenarios), a neighbour as the plan it shared (communicated intent).
Planner section: `collision: {potential: baseline, kappa: ..., margin: ...}`.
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


def energy(rollout: Rollout, context: PlanningContext, cfg: PlannerConfig, *, cull: bool = True) -> Tensor:
    """Distance barrier to every entity path, summed (eq:psi_obstacle) -> [B, N, K, H]."""
    g: BaselineCollision = cfg.collision  # type: ignore[assignment]
    # without covariance the chance-constraint margin vanishes (alpha is irrelevant): d_safe = r_ref
    cost = partial(barrier_cost, alpha=0.5, kappa=g.kappa)
    return collision_energy(rollout, context, cfg, cost, _reach, use_covariance=False, cull=cull)
