"""Pairwise geometry between rollout states and entity paths, shared by the pairwise energy terms."""

from __future__ import annotations

from torch import Tensor


def to_time_major(x: Tensor) -> Tensor:
    """[B, N, A, H, C] -> [B, N, H, A, C] (A = samples K or entities J), so each step is one matrix product."""
    return x.transpose(2, 3)


def squared_distances(p: Tensor, q: Tensor, origin: Tensor) -> Tensor:
    """|p_k,t - q_j,t|^2 for every sample k and entity j at the same step t.

    p [B, N, H, K, 2], q [B, N or 1, H, J, 2] metres, origin [B, N, 1, 1, 2] (the agents' current
    positions: subtracting it keeps the expanded form below accurate in float32) -> [B, N, H, K, J] m^2.
    """
    p = p - origin
    q = q - origin
    cross = p @ q.transpose(-1, -2)
    return ((p * p).sum(-1, keepdim=True) + (q * q).sum(-1).unsqueeze(-2) - 2 * cross).clamp_min(0.0)
