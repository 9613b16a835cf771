"""Boundary potential (paper eq:psi_boundary, weighted as in eq:psi_form_unary).

w_b psi_b with psi_b = kappa_b phi_b^2 + lambda_b phi_b, phi_b = max(0, Phi(p) + eps):
zero deep inside the pattern, growing once an agent is within eps of the boundary or outside it.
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
    """Rollout positions at steps 1..H -> boundary energy [B, N, K, H]."""
    g = cfg.boundary
    phi_b = torch.relu(context.pattern.sdf(context.in_pattern_frame(rollout.step_positions)) + g.margin)  # [B, N, H, K]
    return (g.weight * (g.kappa * phi_b.square() + g.linear * phi_b)).transpose(2, 3)
