"""Pairwise geometry between rollout states and entity paths, shared by the pairwise energy terms."""

from __future__ import annotations

import torch
from torch import Tensor

from collections.abc import Callable

from groundstation.planner.context import Entities
from groundstation.planner.rollout import Rollout

BLOCK_ELEMENTS = 1 << 18  # distances per block in reduce_step_distances (1 MiB of float32: stays in cache)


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


def reduce_step_distances(
    samples: Rollout, q: Tensor, per_entity: Tensor, reduce: Callable[[Tensor, Tensor], Tensor]
) -> Tensor:
    """reduce(d, per_entity) over the entities, one cache-sized block of (agent, step) rows at a time.

    samples.step_positions [B, N, H, K, 2], q [B, N or 1, H, J, 2] metres, per_entity [B, N or 1, 1, 1, J]
    (e.g. a safety distance per entity); reduce(d [R, K, J], per_entity [R, 1, J]) -> [R, K], free to
    overwrite d. Returns [B, N, H, K]. The same numbers as reducing step_distances whole; blocks only keep
    the term's largest intermediate in cache, which halves its time on CPU.
    """
    b, n, h, k, _ = samples.step_positions.shape
    j = q.shape[-2]
    origin = samples.start_position[:, :, None, None, :]
    p = (samples.step_positions - origin).reshape(b * n * h, k, 2)
    q = (q - origin).expand(b, n, h, j, 2).reshape(b * n * h, j, 2)
    extra = per_entity.to(p).expand(b, n, h, 1, j).reshape(b * n * h, 1, j)
    rows = max(1, BLOCK_ELEMENTS // max(1, k * j))
    out = p.new_empty(b * n * h, k)
    for start in range(0, b * n * h, rows):
        stop = start + rows
        out[start:stop] = reduce(torch.cdist(p[start:stop], q[start:stop]), extra[start:stop])
    return out.reshape(b, n, h, k)
