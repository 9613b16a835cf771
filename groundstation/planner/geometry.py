"""Pairwise geometry between rollout states and entity paths, shared by the pairwise energy terms."""

from __future__ import annotations

import torch
from torch import Tensor

from groundstation.planner.context import Entities
from groundstation.planner.rollout import Rollout


def entity_steps(entities: Entities, like: Tensor) -> Tensor:
    """Entity positions at steps 1..H, time-major: mean [B, N|1, J, H+1, 2] -> [B, N|1, H, J, 2]."""
    return entities.mean[:, :, :, 1:].transpose(2, 3).to(like)


def step_distances(samples: Rollout, q: Tensor) -> Tensor:
    """|p_k,t - q_j,t| for every sample k and entity j at the same step t.

    samples.step_positions [B, N, H, K, 2], q [B, N or 1, H, J, 2] metres -> [B, N, H, K, J] metres.
    Both are taken relative to the agents' current positions, which keeps cdist's
    expanded form (|p|^2 + |q|^2 - 2 p.q) accurate in float32 anywhere in the arena.
    """
    b, n, h, k, _ = samples.step_positions.shape
    origin = samples.start_position[:, :, None, None, :]
    p = (samples.step_positions - origin).reshape(b * n * h, k, 2)
    q = (q - origin).reshape(b * n * h, -1, 2)
    return torch.cdist(p, q).reshape(b, n, h, k, -1)
