"""Control effort u^T R u (paper eq:stochasticOC_generic), R = w diag(1 / scale^2).

Normalising each channel by the model's control scale keeps one weight meaningful for any
dynamics (accelerations for a quadrotor, acceleration and turn rate for a fixed-wing).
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
    """Controls [B, N, H, K, nu] -> effort [B, N, K, H]."""
    scale = torch.tensor(cfg.dynamics.control_scale, dtype=rollout.controls.dtype, device=rollout.controls.device)
    return (cfg.control_effort.weight * (rollout.controls / scale).square().sum(dim=-1)).transpose(2, 3)
