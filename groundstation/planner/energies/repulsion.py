"""Neighbour repulsion (paper eq:ms_neighbor, eq:psi_meanshift).

psi_repul = -gamma_r |m_i|, m_i = sum_j K(|p - p_j| / h) p_j / sum_j K(|p - p_j| / h) - p over the
neighbours j, whose positions at rollout step t are their shared plans' step t. A large |m_i| means a
sparse neighbourhood, so the energy favours spreading out. Zero for an agent without neighbours.
"""

from __future__ import annotations

import math
from typing import TYPE_CHECKING

import torch
from torch import Tensor

from groundstation.planner.context import PlanningContext
from groundstation.planner.geometry import entity_steps, step_distances
from groundstation.planner.rollout import Rollout

if TYPE_CHECKING:
    from groundstation.planner.config import PlannerConfig


def energy(rollout: Rollout, context: PlanningContext, cfg: PlannerConfig) -> Tensor:
    """Rollout [B, N, H, K, 2] at steps 1..H, neighbours [B, N, J, H+1, 2] -> repulsion energy [B, N, K, H]."""
    nb = context.neighbours
    p = rollout.step_positions
    if nb is None or nb.count == 0:
        return rollout.future_positions.new_zeros(rollout.future_positions.shape[:-1])
    q = entity_steps(nb, p)  # [B, N, H, J, 2]
    logits = step_distances(rollout, q).square_().mul_(-0.5 / cfg.repulsion.bandwidth**2)  # [B, N, H, K, J]
    valid = nb.valid[:, :, None, None, :]
    w = torch.softmax(logits.masked_fill_(~valid, -math.inf), dim=-1).nan_to_num_(0.0)
    m = w @ q - p  # [B, N, H, K, 2]
    gain = -cfg.repulsion.gain * nb.valid.any(dim=-1)[:, :, None, None].to(p.dtype)
    return (torch.hypot(m[..., 0], m[..., 1]) * gain).transpose(2, 3)
