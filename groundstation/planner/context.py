"""What one planning cycle knows besides the agents' own states: pattern, swarm, neighbours, obstacles.

Shapes: B problems (independent trials, or 1 for a runtime worker), N agents
planned per problem, J entities per agent, M swarm members per problem, H the
horizon. Neighbours and obstacles are the same kind of input, `Entities`: a
predicted mean path per entity (step 0 = now), an optional covariance, a radius
and a validity mask, so every pairwise collision potential treats them alike.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from typing import Protocol

import torch
from torch import Tensor


class Region(Protocol):
    """Anything with a signed distance (groundstation.patterns.Pattern is one)."""

    def sdf(self, p: Tensor) -> Tensor: ...

    @property
    def bounds(self) -> tuple[float, float, float, float]: ...


@dataclass(frozen=True)
class PatternBatch:
    """One pattern per problem (e.g. each trial elastically scaled to its own number of living agents).

    sdf(p [B, ..., 2]) -> [B, ...]: problem b is measured against patterns[b];
    problems sharing a pattern object are evaluated together.
    """

    patterns: tuple[Region, ...]

    @property
    def problems(self) -> int:
        return len(self.patterns)

    def sdf(self, p: Tensor) -> Tensor:
        if p.shape[0] != len(self.patterns):
            raise ValueError(f"positions have {p.shape[0]} problems, the batch has {len(self.patterns)} patterns")
        groups: dict[int, list[int]] = {}
        for b, pattern in enumerate(self.patterns):
            groups.setdefault(id(pattern), []).append(b)
        if len(groups) == 1:
            return self.patterns[0].sdf(p)
        out = p.new_empty(p.shape[:-1])
        for members in groups.values():
            index = torch.tensor(members, device=p.device)
            out[index] = self.patterns[members[0]].sdf(p[index])
        return out

    @property
    def bounds(self) -> tuple[float, float, float, float]:
        boxes = [pattern.bounds for pattern in self.patterns]
        return (min(b[0] for b in boxes), min(b[1] for b in boxes), max(b[2] for b in boxes), max(b[3] for b in boxes))


def sdf_per_problem(region: Region, points: Tensor, batch: int) -> Tensor:
    """Phi of each problem at the same points [..., 2] -> [B, ...], each distinct pattern evaluated once."""
    if getattr(region, "problems", 1) > 1 and not isinstance(region, PatternBatch):
        return region.sdf(points.expand(batch, *points.shape))
    if not isinstance(region, PatternBatch):
        return region.sdf(points).expand(batch, *points.shape[:-1])
    values = {id(pattern): pattern for pattern in region.patterns}
    evaluated = {key: pattern.sdf(points) for key, pattern in values.items()}
    return torch.stack([evaluated[id(pattern)] for pattern in region.patterns])


def pattern_batch(patterns: Region | Sequence[Region]) -> Region:
    """A single pattern as it is (it broadcasts over problems), a sequence as a PatternBatch; a sequence of one
    pattern object (a worker's drones of one group) as that pattern, so that it is sampled and evaluated once."""
    if isinstance(patterns, Sequence):
        return patterns[0] if all(p is patterns[0] for p in patterns) else PatternBatch(tuple(patterns))
    return patterns


@dataclass(frozen=True)
class Entities:
    """Predicted paths of the things agent i must not hit (neighbours' shared plans, tracked obstacles).

    mean:   [B, N, J, H+1, 2] metres, step 0 = now, step t aligned with the rollout's step t.
            N may be 1 to share one set among all agents of a problem (obstacles).
    valid:  [B, N, J] bool, False for padding (fewer neighbours than J, dead agents).
    radius: [B, N, J] metres, body radius of each entity.
    cov:    [B, N, J, H+1, 2, 2] m^2 position covariance, or None when the paths are taken as exact.
    """

    mean: Tensor
    valid: Tensor
    radius: Tensor
    cov: Tensor | None = None

    @staticmethod
    def shared(
        mean: Tensor, radius: float | Tensor, cov: Tensor | None = None, valid: Tensor | None = None
    ) -> Entities:
        """Entities seen by every agent of a problem: mean [B, J, H+1, 2], cov [B, J, H+1, 2, 2],
        valid [B, J], radius a float or [B, J]; returned with N = 1."""
        b, j = mean.shape[:2]
        radius_t = torch.as_tensor(radius, dtype=mean.dtype, device=mean.device).expand(b, j)
        valid_t = torch.ones(b, j, dtype=torch.bool, device=mean.device) if valid is None else valid
        return Entities(
            mean=mean.unsqueeze(1),
            valid=valid_t.unsqueeze(1),
            radius=radius_t.unsqueeze(1),
            cov=None if cov is None else cov.unsqueeze(1),
        )

    @property
    def count(self) -> int:
        return self.mean.shape[2]


@dataclass(frozen=True)
class PlanningContext:
    """Everything but the agents' own states that one cycle of Algorithm 1 reads.

    pattern:    target region, sdf(p [B, ..., 2]) -> [B, ...] (a Pattern broadcasts; PatternBatch per problem).
    occupants:  [B, M, 2] current positions of the swarm members (the planned agents included) that
                occupy grid points for the unoccupied-region attraction (ComputeUnoccupiedRegions).
    occupant_valid: [B, M] bool, or None when all are present.
    neighbours: Entities [B, N, J, H+1, 2]: neighbours' plans shared in the previous cycle (never their
                current samples); they feed the repulsion and the collision terms.
    obstacles:  Entities [B, N or 1, O, H+1, 2]: tracked obstacles, collision terms only.
    alive:      [B, N] bool agents to plan; the others get zero control, or None when all are planned.
    pattern_shift: [B or 1, H, 2] m, how far a moving pattern travels from now to rollout steps 1..H
                (paper, Dynamic Pattern Adaptation: step k is scored against Phi_{t+k}), or None when it stands still.
    """

    pattern: Region
    occupants: Tensor
    occupant_valid: Tensor | None = None
    neighbours: Entities | None = None
    obstacles: Entities | None = None
    alive: Tensor | None = None
    pattern_shift: Tensor | None = None

    def in_pattern_frame(self, step_positions: Tensor) -> Tensor:
        """Rollout positions [B, N, H, K, 2] moved back by the pattern's shift at each step, so that the
        pattern as it is now scores them as the pattern will be then: Phi_{t+k}(p) = Phi_t(p - shift_k)."""
        if self.pattern_shift is None:
            return step_positions
        return step_positions - self.pattern_shift.to(step_positions)[:, None, :, None, :]

    @property
    def collision_entities(self) -> tuple[Entities, ...]:
        """Neighbours and obstacles, the entities of eq:psi_obstacle."""
        return tuple(e for e in (self.neighbours, self.obstacles) if e is not None and e.count > 0)
