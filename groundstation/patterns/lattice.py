"""Inside-lattice sampling, lattice area and elastic sizing of patterns.

The lattice is the square grid of points (i * spacing, j * spacing), i and j
integers, so that every pattern at the same spacing is sampled on the same grid
(EVALUATION.md: coverage and the pattern's area A use the 0.05 m lattice).
Inside means Phi(g) < 0, evaluated in float64 so that the point set does not
depend on the dtype the caller asks for.
"""

from __future__ import annotations

import math
from functools import lru_cache

import torch
from torch import Tensor

from groundstation.patterns.pattern import Pattern

DEFAULT_SPACING = 0.05  # metres (EVALUATION.md)
_CHUNK_POINTS = 1 << 20  # bounds the memory of one sdf evaluation (points x parts x vertices)


def _index_range(lo: float, hi: float, spacing: float) -> tuple[int, int]:
    return math.ceil(lo / spacing - 1e-9), math.floor(hi / spacing + 1e-9)


MAX_LATTICE_POINTS = 5e7  # a 350 m square at 5 cm, 0.8 GB of points: a pattern metres in a kilometre wide room is not


def lattice_points(bounds: tuple[float, float, float, float], spacing: float = DEFAULT_SPACING,
                   *, device=None, dtype: torch.dtype = torch.float64) -> Tensor:
    """All lattice points (multiples of spacing) inside the box `bounds` = (xmin, ymin, xmax, ymax), [M, 2] metres, row-major in y."""
    if not spacing > 0:
        raise ValueError(f"lattice spacing must be positive, found {spacing}")
    i0, i1 = _index_range(bounds[0], bounds[2], spacing)
    j0, j1 = _index_range(bounds[1], bounds[3], spacing)
    if (i1 - i0 + 1) * (j1 - j0 + 1) > MAX_LATTICE_POINTS:
        raise ValueError(f"the pattern spans {bounds[2] - bounds[0]:g} x {bounds[3] - bounds[1]:g} m: too large to "
                         f"sample on a {spacing:g} m lattice (at most {MAX_LATTICE_POINTS:g} points)")
    xs = torch.arange(i0, i1 + 1, device=device, dtype=torch.float64) * spacing
    ys = torch.arange(j0, j1 + 1, device=device, dtype=torch.float64) * spacing
    gy, gx = torch.meshgrid(ys, xs, indexing="ij")
    return torch.stack((gx.reshape(-1), gy.reshape(-1)), dim=-1).to(dtype)


def inside_lattice(pattern: Pattern, spacing: float = DEFAULT_SPACING, *, device=None,
                   dtype: torch.dtype = torch.float32) -> Tensor:
    """Lattice points g with Phi(g) < 0, [M, 2] metres (the paper's G_in; also the planner's unoccupied-region grid).

    A coarser `spacing` gives a coarser grid on the same alignment rule. The
    points are computed once per (pattern, spacing, device) and cached; each
    call returns a fresh tensor.
    """
    device = torch.empty(0, device=device).device  # None -> the default device, so that the cache key is exact
    return _inside_points(pattern, float(spacing), device).to(dtype=dtype, copy=True)


@lru_cache(maxsize=64)
def _inside_points(pattern: Pattern, spacing: float, device: torch.device) -> Tensor:
    candidates = lattice_points(pattern.bounds, spacing, device=device, dtype=torch.float64)
    if len(candidates) == 0:
        return candidates
    inside = torch.cat([pattern.sdf(chunk) < 0 for chunk in candidates.split(_CHUNK_POINTS)])
    return candidates[inside]


def _inside_count(pattern: Pattern, spacing: float) -> int:
    return int(_inside_points(pattern, spacing, torch.device("cpu")).shape[0])


def pattern_area(pattern: Pattern, spacing: float = DEFAULT_SPACING) -> float:
    """Area of the pattern measured on the lattice: (number of inside points) x spacing^2, m^2."""
    return _inside_count(pattern, float(spacing)) * spacing * spacing


def sized_to_area(pattern: Pattern, target_area: float, spacing: float = DEFAULT_SPACING,
                  rel_tol: float = 0.002, max_iter: int = 24) -> Pattern:
    """The pattern scaled about its own origin so that its lattice area is target_area (m^2) within rel_tol.

    Area is s^2 times the unit area only in the continuum; on the lattice it is a
    step function of s, so the scale is found by a secant step on log(area)
    versus log(s) (exactly s^2 in the continuum), guarded by a bisection bracket,
    and the scale whose lattice area is nearest the target is returned. Shapes
    whose edges run along lattice rows (an axis-aligned square centred on a
    lattice point) have coarse steps: (2k + 1)^2 points for a square, so a
    9 m^2 square lands 3.3 % off; everything else lands within 2 % at the
    protocol sizes (see docs/patterns.md).
    Raises ValueError if the pattern is empty or the nearest lattice area is more than 10 % off
    (the lattice is too coarse for the target).
    """
    if not target_area > 0:
        raise ValueError(f"target area must be positive, found {target_area}")
    scale, area = 1.0, pattern_area(pattern, spacing)
    xmin, ymin, xmax, ymax = pattern.bounds
    extent = max(xmax - xmin, ymax - ymin)
    if area == 0 and 0 < extent < 200 * spacing:  # smaller than the lattice: look again at 200 lattice steps across
        scale = 200 * spacing / extent
        area = pattern_area(pattern.scaled(scale), spacing)
    if area == 0:
        raise ValueError("the pattern is empty: no lattice point lies inside it")
    lo, hi = 0.0, math.inf
    scale *= math.sqrt(target_area / area)
    best = (math.inf, scale)
    for _ in range(max_iter):
        area = pattern_area(pattern.scaled(scale), spacing)
        error = area / target_area - 1
        best = min(best, (abs(error), scale))
        if abs(error) <= rel_tol:
            break
        if error < 0:
            lo = max(lo, scale)
        else:
            hi = min(hi, scale)
        if hi - lo < 1e-4 * scale:
            break  # the bracket straddles one jump of the step function: both sides have been seen
        step = scale * math.sqrt(target_area / area) if area > 0 else 2 * scale
        scale = step if lo < step < hi else (lo + hi) / 2 if math.isfinite(hi) else 2 * scale
    if best[0] > 0.1:
        raise ValueError(f"cannot size the pattern to {target_area} m^2 on a {spacing} m lattice (closest: {best[0]:.1%} off); give a larger area")
    return pattern.scaled(best[1])


def elastic_scale(pattern: Pattern, agents: int, reference_agents: int) -> Pattern:
    """The pattern scaled by s = sqrt(N / N_ref) about its own origin, keeping agent density constant (paper, Dynamic Pattern Adaptation)."""
    if agents < 0 or reference_agents <= 0:
        raise ValueError(f"elastic scaling needs agents >= 0 and reference_agents > 0, found {agents} and {reference_agents}")
    if agents == 0:
        raise ValueError("elastic scaling to 0 agents leaves no pattern")
    return pattern.scaled(math.sqrt(agents / reference_agents))
