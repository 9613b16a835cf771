"""Gibbs potentials of the local energy H_i (paper eq:local_gibbs_energy), one module per term.

Every term has one signature, `energy(rollout, context, cfg) -> Tensor[B, N, K, H]` (the energy of
each sample k at steps 1..H; a transposed view of time-major memory is fine); the planner sums the unary terms named in `PlannerConfig.energies`
and the pairwise collision potential named by `PlannerConfig.collision.potential`.

Adding a collision potential (e.g. chance constraint, CVaR) is adding a module with a settings
dataclass (its first field `potential`, the name) and an `energy` function, plus one line in
COLLISION_POTENTIALS. It reads `context.collision_entities` (neighbours and obstacles alike:
mean [B, N, J, H+1, 2], cov [B, N, J, H+1, 2, 2] or None, radius and valid [B, N, J]).
"""

from __future__ import annotations

from collections.abc import Callable, Mapping
from typing import TYPE_CHECKING, Any, NamedTuple

from torch import Tensor

from groundstation.errors import InputError
from groundstation.planner import typed_mapping
from groundstation.planner.context import PlanningContext
from groundstation.planner.energies import attraction, boundary, collision_distance, control_effort, repulsion, velocity
from groundstation.planner.energies import chance_constraint, collision_baseline, cvar
from groundstation.planner.rollout import Rollout

if TYPE_CHECKING:
    from groundstation.planner.config import PlannerConfig

Energy = Callable[[Rollout, PlanningContext, "PlannerConfig"], Tensor]

UNARY_TERMS: dict[str, Energy] = {
    "boundary": boundary.energy,
    "attraction": attraction.energy,
    "repulsion": repulsion.energy,
    "control_effort": control_effort.energy,
    "velocity": velocity.energy,
}


class CollisionPotential(NamedTuple):
    settings: type  # frozen dataclass of the potential's gains, first field `potential`
    energy: Energy


COLLISION_POTENTIALS: dict[str, CollisionPotential] = {
    "distance": CollisionPotential(collision_distance.DistanceCollision, collision_distance.energy),
    "cvar": CollisionPotential(cvar.CvarCollision, cvar.energy),
    "cc": CollisionPotential(chance_constraint.ChanceConstraintCollision, chance_constraint.energy),
    "baseline": CollisionPotential(collision_baseline.BaselineCollision, collision_baseline.energy),
}

CollisionSettings = Any  # an instance of one of COLLISION_POTENTIALS[...].settings
NO_COLLISION = "none"


def build_collision(data: Any, where: str = "planner.collision") -> CollisionSettings | None:
    """Settings of the named collision potential from {"potential": name, gains...}; "none" (or None) disables it.

    A missing `potential` means "distance". Raises InputError naming the bad field.
    """
    if data is None or data == NO_COLLISION:
        return None
    if any(isinstance(data, p.settings) for p in COLLISION_POTENTIALS.values()):
        return data
    if not isinstance(data, Mapping):
        raise InputError(f"expected a mapping or 'none', found {type(data).__name__}", where=where)
    name = data.get("potential", "distance")
    if not isinstance(name, str):
        raise InputError(f"expected a potential name, found {type(name).__name__}", where=f"{where}.potential")
    if name == NO_COLLISION:
        if len(data) > 1:
            raise InputError("potential none takes no gains", where=where)
        return None
    if name not in COLLISION_POTENTIALS:
        choices = ", ".join([*COLLISION_POTENTIALS, NO_COLLISION])
        raise InputError(f"expected one of {choices}, found {name!r}", where=f"{where}.potential")
    return typed_mapping.load(COLLISION_POTENTIALS[name].settings, data, where)


def collision_energy(cfg: PlannerConfig) -> Energy | None:
    """The energy function of the configured collision potential, or None when disabled."""
    if cfg.collision is None:
        return None
    return COLLISION_POTENTIALS[cfg.collision.potential].energy


__all__ = ["COLLISION_POTENTIALS", "NO_COLLISION", "UNARY_TERMS", "build_collision", "collision_energy"]
