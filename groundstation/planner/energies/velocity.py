"""Hover preference: a quadratic speed cost w |v / v_scale|^2 at every step (a unary smoothness potential,
paper eq:jointDistribution_t: "trajectory smoothness").

Without it a double integrator keeps gliding wherever no other term acts (u = 0 holds the velocity),
so a formation never settles; with it an agent that has nowhere better to be comes to rest.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

import torch
from torch import Tensor

from groundstation.planner.context import PlanningContext
from groundstation.planner.rollout import Rollout

if TYPE_CHECKING:
    from groundstation.planner.config import PlannerConfig


def energy(rollout: Rollout, context: PlanningContext, cfg: PlannerConfig) -> Tensor:
    """Rollout states at steps 1..H -> speed cost [B, N, K, H]."""
    v = cfg.dynamics.velocity(rollout.states)  # [B, N, H, K, 2]
    if context.pattern_shift is not None:
        # a moving pattern: come to rest relative to it (its velocity over each rollout step)
        shift = context.pattern_shift.to(v)
        v = v - (torch.diff(shift, dim=1, prepend=torch.zeros_like(shift[:, :1])) / rollout.dt)[:, None, :, None, :]
    g = cfg.velocity
    return (g.weight / g.scale**2 * (v[..., 0].square() + v[..., 1].square())).transpose(2, 3)
