"""Unoccupied regions of the pattern and the mean shift towards them (paper eq:attraction).

Candidate points g_k are the nodes of a square grid (spacing `grid_spacing`)
that lie inside the pattern (Phi(g_k) < 0); a node is unoccupied when no swarm
member is within r_occupy (ComputeUnoccupiedRegions in Algorithm 1). The mean
shift at p is a(p) = S1(p) / S0(p) - p with

    S0(p) = sum_k K(|p - g_k| / h) 1_unocc(g_k),   S1(p) = sum_k K(|p - g_k| / h) g_k 1_unocc(g_k),

K(u) = exp(-u^2 / 2). Two evaluations:

- `exact_centroid`: the sums over every unoccupied point at every query (a softmax, stable at any distance);
- `MeanShiftField`: the centroid S1 / S0 once per cycle at every grid node (the Gaussian is
  separable, so the sums over the whole grid are two small matrix products, exact at the nodes,
  done in float64 so that S0 does not underflow within ~38 h of the nearest unoccupied point),
  then bilinear interpolation of the centroid at the queries. Queries beyond the grid read the
  centroid at the nearest grid point: far from the pattern the centroid barely moves, and
  a = centroid - p keeps its dominant part (the distance) exact.

Problems that share their pattern object and their swarm (a worker's drones of one group, each
planned as its own problem) have the same grid: it is built, and its field summed, once for them.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import torch
import torch.nn.functional as F
from torch import Tensor

from groundstation.planner.context import PatternBatch, Region, pattern_batch, sdf_per_problem


@dataclass(frozen=True)
class UnoccupiedGrid:
    """Candidate grid of one cycle.

    xs: [Gx] node x coordinates (m), ys: [Gy] node y coordinates (m), both evenly spaced by `spacing`.
    unoccupied: [U, Gy, Gx] bool, one row per distinct problem: inside its pattern and farther than r_occupy
    from its swarm. rows: [B] long, the row of each problem.
    """

    xs: Tensor
    ys: Tensor
    spacing: float
    unoccupied: Tensor
    rows: Tensor

    def per_problem(self) -> Tensor:
        """unoccupied of every problem, [B, Gy, Gx]."""
        return self.unoccupied[self.rows]

    @property
    def points(self) -> Tensor:
        """All nodes, [Gy * Gx, 2] metres, row-major (y slow, x fast) like `unoccupied.flatten(1)`."""
        gy, gx = torch.meshgrid(self.ys, self.xs, indexing="ij")
        return torch.stack((gx, gy), dim=-1).reshape(-1, 2)


def unoccupied_grid(
    pattern: Region,
    occupants: Tensor,
    occupant_valid: Tensor | None,
    r_occupy: float,
    spacing: float,
    margin: float,
) -> UnoccupiedGrid:
    """Grid over the pattern's bounds grown by `margin` metres, snapped to multiples of `spacing`.

    occupants [B, M, 2] metres, occupant_valid [B, M] bool or None -> UnoccupiedGrid with B problems.
    """
    dtype, device = occupants.dtype, occupants.device
    first, rows = distinct_problems(pattern, occupants, occupant_valid)
    if first is not None:
        pattern = pattern_batch([pattern.patterns[i] for i in first.tolist()]) \
            if isinstance(pattern, PatternBatch) else pattern
        occupants = occupants[first]
        occupant_valid = None if occupant_valid is None else occupant_valid[first]
    xmin, ymin, xmax, ymax = pattern.bounds
    ix0, ix1 = math.floor((xmin - margin) / spacing), math.ceil((xmax + margin) / spacing)
    iy0, iy1 = math.floor((ymin - margin) / spacing), math.ceil((ymax + margin) / spacing)
    batch = occupants.shape[0]
    nodes = _nodes(pattern, (ix0, ix1, iy0, iy1, spacing, batch), device, dtype)
    unoccupied = nodes.inside.flatten(1).clone()  # [B, G]
    if occupants.shape[1]:
        # the distances of every node, then the candidates': cdist over the candidates alone is a differently shaped
        # product whose rounding may differ, and the unoccupied set (so every result) would then not be as before
        d2 = torch.cdist(nodes.points.expand(batch, -1, -1), occupants)[:, nodes.candidates].square_()  # [B, C, M]
        if occupant_valid is not None:
            d2.masked_fill_(~occupant_valid.unsqueeze(1), math.inf)
        unoccupied[:, nodes.candidates] &= ~(d2 <= r_occupy**2).any(dim=-1)
    return UnoccupiedGrid(xs=nodes.xs, ys=nodes.ys, spacing=spacing, unoccupied=unoccupied.reshape(nodes.inside.shape),
                          rows=rows)


@dataclass(frozen=True)
class _Nodes:
    """The candidate grid of a pattern: xs [Gx], ys [Gy], points [1, G, 2] (row-major), inside [B, Gy, Gx] (Phi < 0)
    and candidates [C]: the nodes inside some problem's pattern, the only ones that can be unoccupied."""

    xs: Tensor
    ys: Tensor
    points: Tensor
    inside: Tensor
    candidates: Tensor


_NODES_KEPT = 8
_nodes_kept: list[tuple[tuple[object, ...], tuple, _Nodes]] = []  # newest first: (patterns, geometry, nodes)


def _nodes(pattern: Region, geometry: tuple[int, int, int, int, float, int], device: torch.device,
           dtype: torch.dtype) -> _Nodes:
    """The grid of `pattern` over geometry (ix0, ix1, iy0, iy1, spacing, batch), kept for the last few patterns.

    A pattern's inside nodes do not move with the swarm, yet Phi at every node (about 7 400 for a letter with
    the field's margin) was a tenth of a planning cycle, every cycle. Kept by the pattern objects' identity
    (patterns are immutable, and kept alive here, so an identity cannot be reused while its entry stands)."""
    members = pattern.patterns if isinstance(pattern, PatternBatch) else (pattern,)
    key = (*geometry, device, dtype)
    for kept, kept_key, nodes in _nodes_kept:
        if kept_key == key and len(kept) == len(members) and all(a is b for a, b in zip(kept, members)):
            return nodes
    ix0, ix1, iy0, iy1, spacing, batch = geometry
    # nodes in float64, like groundstation.patterns.inside_lattice, so the inside set does not depend on dtype
    xs = torch.arange(ix0, ix1 + 1, device=device, dtype=torch.float64) * spacing
    ys = torch.arange(iy0, iy1 + 1, device=device, dtype=torch.float64) * spacing
    gy, gx = torch.meshgrid(ys, xs, indexing="ij")
    grid = torch.stack((gx, gy), dim=-1)  # [Gy, Gx, 2]
    inside = sdf_per_problem(pattern, grid, batch) < 0  # [B, Gy, Gx]
    nodes = _Nodes(xs=xs.to(dtype), ys=ys.to(dtype), points=grid.to(dtype).reshape(1, -1, 2), inside=inside,
                   candidates=inside.flatten(1).any(dim=0).nonzero().squeeze(1))
    _nodes_kept.insert(0, (members, key, nodes))
    del _nodes_kept[_NODES_KEPT:]
    return nodes


def distinct_problems(pattern: Region, occupants: Tensor, occupant_valid: Tensor | None
                      ) -> tuple[Tensor | None, Tensor]:
    """Which problems have the same grid: the same pattern object and the same swarm (occupants [B, M, 2] and
    their valid mask [B, M]). -> (first [U]: one problem of each distinct kind, or None when every problem is
    distinct; rows [B]: the distinct kind of each problem, an index into `first`)."""
    batch, device = occupants.shape[0], occupants.device
    if isinstance(pattern, PatternBatch):
        ids: dict[int, int] = {}
        kinds = [ids.setdefault(id(p), len(ids)) for p in pattern.patterns]
    elif getattr(pattern, "problems", 1) > 1:  # a pattern per problem that cannot be told apart by object
        return None, torch.arange(batch, device=device)
    else:
        kinds = [0] * batch
    valid = torch.ones(occupants.shape[:2], dtype=torch.bool, device=device) if occupant_valid is None \
        else occupant_valid
    key = torch.cat((torch.tensor(kinds, dtype=occupants.dtype, device=device).unsqueeze(1),
                     occupants.masked_fill(~valid.unsqueeze(-1), 0.0).flatten(1), valid.to(occupants.dtype)), dim=1)
    distinct, rows = torch.unique(key, dim=0, return_inverse=True)
    if len(distinct) == batch:
        return None, torch.arange(batch, device=device)
    first = torch.full((len(distinct),), batch, device=device).scatter_reduce(
        0, rows, torch.arange(batch, device=device), reduce="amin")
    return first, rows


def exact_centroid(grid: UnoccupiedGrid, p: Tensor, bandwidth: float, chunk: int = 8192) -> tuple[Tensor, Tensor]:
    """S1(p) / S0(p) summed over every unoccupied point: p [B, P, 2] -> (centroid [B, P, 2], has_points [B, P]).

    has_points is False where the problem has no unoccupied point at all (the centroid is then p).
    Queries are processed `chunk` at a time to bound memory (B x chunk x the most unoccupied points).
    """
    mask = grid.per_problem().flatten(1)  # [B, G]
    count = mask.sum(dim=1)
    width = max(int(count.max()), 1)
    # each problem's unoccupied points first, padded to the same count (padding masked out below)
    order = torch.argsort(mask.to(torch.int8), dim=1, descending=True, stable=True)[:, :width]
    points = grid.points.to(p)[order]  # [B, W, 2]
    real = torch.arange(width, device=p.device) < count.unsqueeze(1)  # [B, W]
    has = (count > 0).unsqueeze(1).expand(p.shape[:2])
    out = []
    for start in range(0, p.shape[1], chunk):
        logits = torch.cdist(p[:, start : start + chunk], points).square_().mul_(-0.5 / bandwidth**2)
        w = torch.softmax(logits.masked_fill_(~real.unsqueeze(1), -math.inf), dim=-1).nan_to_num_(0.0)
        out.append(w @ points)
    centroid = torch.cat(out, dim=1)
    return torch.where(has.unsqueeze(-1), centroid, p), has


@dataclass(frozen=True)
class MeanShiftField:
    """The centroid S1 / S0 at every grid node, [U, 2, Gy, Gx] in the queries' dtype, and the grid's geometry.

    has_points [U]: whether a distinct problem has any unoccupied point (otherwise there is nothing to attract to);
    rows [B]: the distinct problem of each problem (UnoccupiedGrid.rows).
    """

    centroids: Tensor
    has_points: Tensor
    rows: Tensor
    x0: float
    y0: float
    spacing: float

    @staticmethod
    def build(grid: UnoccupiedGrid, bandwidth: float) -> MeanShiftField:
        """Exact node sums via the separable kernel, S = Ky @ (U * [1, g_x, g_y]) @ Kx^T, in float64."""
        xs, ys = grid.xs.double(), grid.ys.double()
        kx = torch.exp(-(xs[:, None] - xs[None, :]).square() / (2 * bandwidth**2))  # [Gx, Gx]
        ky = torch.exp(-(ys[:, None] - ys[None, :]).square() / (2 * bandwidth**2))  # [Gy, Gy]
        u = grid.unoccupied.double()  # [B, Gy, Gx]
        sums = ky @ torch.stack((u, u * xs, u * ys[:, None]), dim=1) @ kx.T  # [B, 3, Gy, Gx]
        s0 = sums[:, :1]
        nodes = torch.stack(torch.meshgrid(ys, xs, indexing="ij")[::-1])  # [2, Gy, Gx] (x, y)
        # S0 underflows only ~38 h away from every unoccupied point; such a node reads its own position
        centroids = torch.where(s0 > 1e-300, sums[:, 1:] / s0.clamp_min(1e-300), nodes)
        return MeanShiftField(
            centroids=centroids.to(grid.xs.dtype),
            has_points=grid.unoccupied.flatten(1).any(dim=1),
            rows=grid.rows,
            x0=float(grid.xs[0]),
            y0=float(grid.ys[0]),
            spacing=grid.spacing,
        )

    def centroid_xy(self, p: Tensor) -> tuple[Tensor, Tensor]:
        """Bilinearly interpolated centroid at p [B, ..., 2] -> (c_x, c_y), each [B, ...] metres."""
        batch, gy, gx = len(self.rows), self.centroids.shape[2], self.centroids.shape[3]
        lo = torch.tensor((self.x0, self.y0), dtype=p.dtype, device=p.device)
        extent = torch.tensor(((gx - 1) * self.spacing, (gy - 1) * self.spacing), dtype=p.dtype, device=p.device)
        # align_corners=True maps -1 / +1 to the first / last node; border padding clamps outside queries
        grid = ((p - lo) * (2 / extent) - 1).reshape(batch, -1, 1, 2)
        c = F.grid_sample(self.centroids[self.rows].to(p.dtype), grid, mode="bilinear", padding_mode="border",
                          align_corners=True)
        return c[:, 0].reshape(p.shape[:-1]), c[:, 1].reshape(p.shape[:-1])

    def centroid(self, p: Tensor) -> tuple[Tensor, Tensor]:
        """Interpolated centroid at p [B, ..., 2] -> (centroid [B, ..., 2], has_points [B, ...])."""
        cx, cy = self.centroid_xy(p)
        has = self.problem_has_points().reshape(-1, *([1] * (p.dim() - 2))).expand(p.shape[:-1])
        return torch.where(has.unsqueeze(-1), torch.stack((cx, cy), dim=-1), p), has

    def problem_has_points(self) -> Tensor:
        """has_points of every problem, [B]."""
        return self.has_points[self.rows]
