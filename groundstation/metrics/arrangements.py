"""Fixed arrangements of N agents in a pattern, to read the coverage metric against (EVALUATION.md, "Metrics").

The coverage of a formation means little without what an arrangement of as many agents can reach in the
same shape. Two references, both on the pattern's inside lattice:

- the centroidal Voronoi arrangement (Lloyd's iteration): evenly spread agents, the arrangement that
  EVALUATION.md's calibration names (99-100 % on a disk and on stroke letters);
- a coverage-optimised arrangement: Lloyd's result moved by gradient descent on a smooth form of the
  coverage shortfall, which places agents for the metric itself (at the strokes' edges and corners,
  where an even spread leaves slivers uncovered).

Neither is a planner: they say where the metric's ceiling lies for a shape and a swarm size.
Positions are [N, 2] metres in the lattice's dtype.
"""

from __future__ import annotations

import torch
from torch import Tensor

from groundstation.metrics.formation import coverage
from groundstation.patterns import Pattern

LLOYD_TOLERANCE_M = 1e-7  # Lloyd's iteration stops once no agent moves further in one step
OUTSIDE_WEIGHT = 10.0  # keeps optimised agents inside the pattern (Phi < 0): the pattern score stays 1
CHECK_EVERY = 50  # steps between two exact coverage measurements of the optimisation


def lloyd_arrangement(lattice: Tensor, agents: int, generator: torch.Generator, iterations: int = 300) -> Tensor:
    """Centroidal Voronoi arrangement of `agents` on lattice [M, 2] (the pattern's inside points) -> [N, 2].

    Starts from `agents` distinct lattice points drawn with `generator`; each step moves every agent to the
    centroid of the lattice points nearest to it (an agent whose cell is empty stays where it is). Lloyd's
    iteration ends in a local optimum, which depends on the start."""
    if not 0 < agents <= lattice.shape[0]:
        raise ValueError(f"need 1 to {lattice.shape[0]} agents for this lattice, found {agents}")
    p = lattice[torch.randperm(lattice.shape[0], generator=generator)[:agents]].clone()
    for _ in range(iterations):
        owner = torch.cdist(lattice, p).argmin(dim=1)
        counts = torch.bincount(owner, minlength=agents).to(p.dtype).unsqueeze(-1)
        sums = torch.zeros_like(p).index_add_(0, owner, lattice)
        moved = torch.where(counts > 0, sums / counts.clamp_min(1.0), p)
        step = (moved - p).abs().max().item()
        p = moved
        if step < LLOYD_TOLERANCE_M:
            break
    return p


def coverage_arrangement(pattern: Pattern, lattice: Tensor, r_cover: float, start: Tensor, *, steps: int = 1500,
                         lr: float = 0.01, softness_m: float = 0.02, slack_m: float = 0.01) -> Tensor:
    """The agents start [N, 2] moved to cover lattice [M, 2] within r_cover (m) -> [N, 2], never less covered.

    Adam on sum_g relu(softmin_i |g - p_i| - (r_cover - slack))^2 + OUTSIDE_WEIGHT sum_i relu(Phi(p_i))^2:
    the soft minimum (temperature softness_m) lets every agent near an uncovered point feel it, and the
    slack aims a little inside r_cover so that the metric's strict < holds. Returns the arrangement of the
    highest exact coverage seen (measured every CHECK_EVERY steps, the start included)."""
    best, best_coverage = start.clone(), coverage(start, lattice, r_cover).item()
    p = start.clone().requires_grad_(True)
    optimiser = torch.optim.Adam([p], lr=lr)
    for step in range(1, steps + 1):
        nearest = -softness_m * torch.logsumexp(-torch.cdist(lattice, p) / softness_m, dim=1)
        shortfall = torch.relu(nearest - (r_cover - slack_m)).square().sum()
        outside = torch.relu(pattern.sdf(p)).square().sum()
        optimiser.zero_grad()
        (shortfall + OUTSIDE_WEIGHT * outside).backward()
        optimiser.step()
        if step % CHECK_EVERY == 0 or step == steps:
            with torch.no_grad():
                inside = bool((pattern.sdf(p) < 0).all())
                value = coverage(p.detach(), lattice, r_cover).item()
            if inside and value > best_coverage:
                best, best_coverage = p.detach().clone(), value
    return best
