"""Who is a neighbour, and their shared plans as collision/repulsion entities.

Each agent sees the agents within the sensing radius (at most the nearest
`max_neighbours`) only through the trajectories they shared in the previous
planning cycle, never through their current samples (paper, Probabilistic
Trajectory Modeling). The batch simulator builds them with `neighbour_entities`;
a runtime worker receives them over the bus and wraps them with `Entities.shared`
(or builds [1, n, J, ...] tensors for the n drones it hosts).
"""

from __future__ import annotations

import math

import torch
from torch import Tensor

from groundstation.planner.context import Entities


def advance_plans(trajectories: Tensor) -> Tensor:
    """Plans shared one cycle ago, re-indexed to start now: [..., H+1, 2] -> [..., H+1, 2].

    Step t of the result is step t+1 of the old plan; the missing last step continues the
    old plan's final velocity (the neighbour's plan is one cycle old: predict it one step).
    """
    last = 2 * trajectories[..., -1:, :] - trajectories[..., -2:-1, :]
    return torch.cat((trajectories[..., 1:, :], last), dim=-2)


def hold_plans(positions: Tensor, horizon: int) -> Tensor:
    """Plans of agents that have not shared one yet: staying at positions [..., 2] -> [..., H+1, 2]."""
    return positions.unsqueeze(-2).expand(*positions.shape[:-1], horizon + 1, 2).clone()


def select_neighbours(
    positions: Tensor,
    alive: Tensor | None,
    sensing_radius: float,
    max_neighbours: int,
    plans: Tensor | None = None,
) -> tuple[Tensor, Tensor]:
    """The nearest other living agents within `sensing_radius` of each agent.

    positions [B, N, 2] metres, alive [B, N] bool or None, plans [B, N, H+1, 2] or None ->
    (index [B, N, J] long into the N agents, valid [B, N, J] bool), J = min(max_neighbours, N - 1).
    With plans, "nearest" is the closest approach of the two plans over the horizon, so that an
    agent rushing in from beyond the nearest few is seen before it arrives; without, the current
    distance. Padding slots (fewer neighbours than J) have valid False; dead agents have none.
    """
    b, n = positions.shape[:2]
    j = min(max_neighbours, n - 1)
    if j <= 0:
        empty = torch.zeros(b, n, 0, dtype=torch.long, device=positions.device)
        return empty, empty.bool()
    d = torch.cdist(positions, positions)
    eye = torch.eye(n, dtype=torch.bool, device=positions.device)
    blocked = eye.expand(b, n, n) | (d > sensing_radius)
    if alive is not None:
        blocked = blocked | ~alive.unsqueeze(1) | ~alive.unsqueeze(2)
    if plans is not None:
        steps = plans.transpose(1, 2)  # [B, H+1, N, 2]
        d = torch.cdist(steps, steps).amin(dim=1)  # closest approach [B, N, N]
    dist, index = torch.topk(d.masked_fill(blocked, math.inf), j, dim=-1, largest=False)
    return index, dist.isfinite()


def neighbour_entities(
    positions: Tensor,
    shared_plans: Tensor,
    alive: Tensor | None,
    sensing_radius: float,
    max_neighbours: int,
    agent_radius: float,
    shared_cov: Tensor | None = None,
) -> Entities:
    """Neighbours of every agent as Entities, from the swarm's shared plans.

    positions [B, N, 2] now (who is within range), shared_plans [B, N, H+1, 2] already aligned to
    start now (see advance_plans; they also rank the neighbours by closest approach),
    shared_cov [B, N, H+1, 2, 2] or None -> Entities [B, N, J, H+1, 2].
    """
    index, valid = select_neighbours(positions, alive, sensing_radius, max_neighbours, shared_plans)
    b, n, j = index.shape
    batch = torch.arange(b, device=positions.device)[:, None, None]
    mean = shared_plans[batch, index]  # [B, N, J, H+1, 2]
    cov = None if shared_cov is None else shared_cov[batch, index]
    radius = torch.full((b, n, j), agent_radius, dtype=positions.dtype, device=positions.device)
    return Entities(mean=mean, valid=valid, radius=radius, cov=cov)
