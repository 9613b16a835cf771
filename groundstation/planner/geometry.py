"""Pairwise geometry between rollout states and entity paths, shared by the pairwise energy terms."""

from __future__ import annotations

import torch
from torch import Tensor


def to_time_major(x: Tensor) -> Tensor:
    """[B, N, A, H, C] -> [B, N, H, A, C] (A = samples K or entities J), so each step is one distance block."""
    return x.transpose(2, 3)


def step_distances(p: Tensor, q: Tensor, origin: Tensor) -> Tensor:
    """|p_k,t - q_j,t| for every sample k and entity j at the same step t.

    p [B, N, H, K, 2], q [B, N or 1, H, J, 2] metres, origin [B, N, 1, 1, 2] (the agents' current
    positions: distances are taken relative to it, which keeps cdist's expanded form accurate in
    float32) -> [B, N, H, K, J] metres.
    """
    b, n, h, k, _ = p.shape
    p = (p - origin).reshape(b * n * h, k, 2)
    q = (q - origin).reshape(b * n * h, -1, 2)
    return torch.cdist(p, q).reshape(b, n, h, k, -1)
