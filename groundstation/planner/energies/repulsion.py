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
from groundstation.planner.geometry import step_distances, to_time_major
from groundstation.planner.rollout import Rollout

if TYPE_CHECKING:
    from groundstation.planner.config import PlannerConfig


def energy(rollout: Rollout, context: PlanningContext, cfg: PlannerConfig) -> Tensor:
    """Rollout positions [B, N, K, H+1, 2], neighbours [B, N, J, H+1, 2] -> repulsion energy [B, N, K, H]."""
    nb = context.neighbours
    p = rollout.future_positions
    if nb is None or nb.count == 0:
        return p.new_zeros(p.shape[:-1])
    p_t = to_time_major(p)  # [B, N, H, K, 2]
    q_t = to_time_major(nb.mean[..., 1:, :].to(p))  # [B, N, H, J, 2]
    origin = rollout.positions[:, :, :1, :1, :]
    logits = step_distances(p_t, q_t, origin).square_().mul_(-0.5 / cfg.repulsion.bandwidth**2)  # [B, N, H, K, J]
    valid = nb.valid[:, :, None, None, :]
    w = torch.softmax(logits.masked_fill(~valid, -math.inf), dim=-1).nan_to_num(0.0)
    m = w @ q_t - p_t  # [B, N, H, K, 2]
    gain = -cfg.repulsion.gain * nb.valid.any(dim=-1)[:, :, None, None].to(p.dtype)
    return (torch.hypot(m[..., 0], m[..., 1]) * gain).transpose(2, 3)
