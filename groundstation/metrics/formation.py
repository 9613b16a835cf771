"""Formation metrics (paper, Performance Metrics; definitions fixed by EVALUATION.md "Metrics").

Every function is batched over leading dims (trials, time steps, ...):
positions [..., N, 2] metres, alive [..., N] bool (dead agents are ignored; None:
all alive). Results are tensors [...] in the positions' dtype and device.
"""

from __future__ import annotations

import math
from typing import TypedDict

import torch
from torch import Tensor

from groundstation.patterns import DEFAULT_SPACING, Pattern, inside_lattice

COVER_RADIUS_FACTOR = 0.7  # r_cover = 0.7 d_hex (EVALUATION.md)
COMPOSITE_WEIGHTS = (0.4, 0.3, 0.3)  # alpha_s, alpha_u, alpha_c of eq:formation_score (EVALUATION.md)
_CHUNK_ELEMENTS = 1 << 22  # distances held at once when covering a large lattice


def _alive_mask(positions: Tensor, alive: Tensor | None) -> Tensor:
    if alive is None:
        return torch.ones(positions.shape[:-1], dtype=torch.bool, device=positions.device)
    return alive.to(device=positions.device, dtype=torch.bool).expand(positions.shape[:-1])


def _distances(a: Tensor, b: Tensor) -> Tensor:
    """|a_i - b_j|, a [..., P, 2], b [..., R, 2] -> [..., P, R]; exact (no matmul expansion) so that thresholds hold."""
    batch = torch.broadcast_shapes(a.shape[:-2], b.shape[:-2])
    return torch.cdist(a.expand(*batch, *a.shape[-2:]), b.expand(*batch, *b.shape[-2:]),
                       compute_mode="donot_use_mm_for_euclid_dist")


def pattern_score(positions: Tensor, pattern: Pattern, alive: Tensor | None = None) -> Tensor:
    """S_pattern = |{i : Phi(p_i) < 0}| / N over living agents (paper, Performance Metrics). [..., N, 2] -> [...]; 0 with none alive."""
    alive = _alive_mask(positions, alive)
    inside = (pattern.sdf(positions) < 0) & alive
    return inside.sum(-1).to(positions.dtype) / alive.sum(-1).clamp_min(1).to(positions.dtype)


def _pairwise_masked(positions: Tensor, alive: Tensor) -> Tensor:
    """[..., N, N] agent-agent distances with inf on the diagonal and for dead agents."""
    d = _distances(positions, positions)
    n = positions.shape[-2]
    invalid = torch.eye(n, dtype=torch.bool, device=positions.device) | ~alive.unsqueeze(-1) | ~alive.unsqueeze(-2)
    return d.masked_fill(invalid, math.inf)


def nearest_neighbour_distance(positions: Tensor, alive: Tensor | None = None) -> Tensor:
    """Each living agent's distance to its nearest living neighbour, [..., N] metres (inf for dead or lonely agents)."""
    return _pairwise_masked(positions, _alive_mask(positions, alive)).min(dim=-1).values


def uniformity(positions: Tensor, alive: Tensor | None = None) -> Tensor:
    """S_unif = 1 / (1 + CV_nn), CV_nn = std / mean of the nearest-neighbour distances of living agents.

    std is the population standard deviation. [..., N, 2] -> [...]; NaN where fewer than 2 agents live.
    """
    alive = _alive_mask(positions, alive)
    nn = nearest_neighbour_distance(positions, alive)
    weight = alive.to(positions.dtype)
    count = weight.sum(-1)
    nn = torch.where(alive, nn, torch.zeros_like(nn))
    mean = nn.sum(-1) / count
    var = (((nn - mean.unsqueeze(-1)) * weight) ** 2).sum(-1) / count
    score = 1 / (1 + var.sqrt() / mean)
    return torch.where(count >= 2, score, torch.full_like(score, math.nan))


def cover_radius(area_m2: float, agents: int) -> float:
    """r_cover = 0.7 d_hex, d_hex = sqrt(2 A / (sqrt(3) N)): the spacing of a hexagonal lattice of N points filling A (EVALUATION.md)."""
    if not area_m2 > 0 or agents <= 0:
        raise ValueError(f"cover radius needs a positive area and agent count, found {area_m2} m^2 and {agents}")
    return COVER_RADIUS_FACTOR * math.sqrt(2 * area_m2 / (math.sqrt(3) * agents))


def coverage(positions: Tensor, lattice: Tensor, r_cover: float | Tensor, alive: Tensor | None = None,
             lattice_mask: Tensor | None = None) -> Tensor:
    """S_cover: fraction of inside lattice points g with min_i |g - p_i| < r_cover over living agents (paper, Performance Metrics).

    positions [..., N, 2]; lattice [M, 2] or [..., M, 2] (the pattern's inside
    lattice, see patterns.inside_lattice); r_cover metres, a float or [...];
    lattice_mask [..., M] bool marks valid points of a padded lattice. Returns [...].
    """
    alive = _alive_mask(positions, alive)
    lattice = lattice.to(device=positions.device, dtype=positions.dtype)
    r = torch.as_tensor(r_cover, dtype=positions.dtype, device=positions.device)
    batch = torch.broadcast_shapes(positions.shape[:-2], lattice.shape[:-2], r.shape,
                                   lattice_mask.shape[:-1] if lattice_mask is not None else ())
    m, n = lattice.shape[-2], positions.shape[-2]
    chunk = max(1, _CHUNK_ELEMENTS // max(1, n * math.prod(batch)))
    covered = []
    for start in range(0, m, chunk):
        d = _distances(lattice[..., start:start + chunk, :], positions)  # [..., m, N]
        nearest = d.masked_fill(~alive.unsqueeze(-2), math.inf).min(dim=-1).values
        covered.append(nearest < r.unsqueeze(-1))
    hits = torch.cat(covered, dim=-1) if covered else torch.zeros((*batch, 0), dtype=torch.bool, device=positions.device)
    if lattice_mask is None:
        return hits.sum(-1).to(positions.dtype) / m
    valid = lattice_mask.to(device=positions.device, dtype=torch.bool)
    return (hits & valid).sum(-1).to(positions.dtype) / valid.sum(-1).to(positions.dtype)


def composite(pattern_score: Tensor, uniformity: Tensor, coverage: Tensor,
              weights: tuple[float, float, float] = COMPOSITE_WEIGHTS) -> Tensor:
    """S_form = 0.4 S_pattern + 0.3 S_unif + 0.3 S_cover (paper eq:formation_score, weights from EVALUATION.md)."""
    ws, wu, wc = weights
    return ws * pattern_score + wu * uniformity + wc * coverage


def convergence_step(coverage_series: Tensor, fraction: float = 0.95, final_steps: int = 5) -> Tensor:
    """First step (0-based index along the last dim) at which coverage reaches fraction x its final value.

    final = mean of the last `final_steps` steps (EVALUATION.md). coverage_series [..., T] -> [...] int64.
    """
    if coverage_series.shape[-1] == 0:
        raise ValueError("convergence_step needs at least one step")
    final = coverage_series[..., -final_steps:].mean(dim=-1, keepdim=True)
    reached = coverage_series >= fraction * final
    # argmax returns the first maximum: the first True (one always exists: some of the last steps reach their mean)
    return reached.to(torch.uint8).argmax(dim=-1)


def min_separation(positions: Tensor, alive: Tensor | None = None) -> Tensor:
    """Smallest centre distance between two living agents, [..., N, 2] -> [...] metres (inf with fewer than 2 alive).

    For a run, pass positions [..., T, N, 2] and take .amin(-1) over T.
    """
    return _pairwise_masked(positions, _alive_mask(positions, alive)).flatten(-2).min(dim=-1).values


class FormationMetrics(TypedDict):
    """What formation_metrics returns: tensors [...] (area_m2 is a float)."""

    pattern_score: Tensor
    uniformity: Tensor
    coverage: Tensor
    composite: Tensor
    min_separation: Tensor
    r_cover: Tensor
    area_m2: float


def formation_metrics(positions: Tensor, pattern: Pattern, alive: Tensor | None = None,
                      spacing: float = DEFAULT_SPACING) -> FormationMetrics:
    """All per-configuration metrics of positions [..., N, 2] against one pattern, as EVALUATION.md defines them.

    The area A and the coverage grid are the pattern's inside lattice at `spacing`;
    r_cover uses the number of living agents of each configuration.
    """
    alive = _alive_mask(positions, alive)
    lattice = inside_lattice(pattern, spacing, device=positions.device, dtype=positions.dtype)
    area = lattice.shape[0] * spacing * spacing
    if area == 0:
        raise ValueError("the pattern has no lattice point inside it")
    living = alive.sum(-1).clamp_min(1).to(positions.dtype)
    r_cover = COVER_RADIUS_FACTOR * torch.sqrt(2 * area / (math.sqrt(3) * living))
    score = pattern_score(positions, pattern, alive)
    unif = uniformity(positions, alive)
    cover = coverage(positions, lattice, r_cover, alive)
    return FormationMetrics(pattern_score=score, uniformity=unif, coverage=cover,
                            composite=composite(score, unif, cover), min_separation=min_separation(positions, alive),
                            r_cover=r_cover, area_m2=area)
