"""Exact signed distance functions of primitive regions, in torch.

Every sdf takes p [..., 2] (metres, any leading dims, float32/float64, CPU or GPU)
and returns [...] metres, negative inside (paper eq:sdf_def). Distances use
`safe_norm`, whose gradient is finite at zero, so autograd through a pattern
never yields NaN (the planner differentiates or samples Phi freely).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Literal

import torch
from torch import Tensor

from groundstation.patterns.pattern import Bounds, Pattern, rotate

Point = tuple[float, float]


def safe_norm(v: Tensor) -> Tensor:
    """Euclidean norm over the last dim, [..., 2] -> [...]; clamped at the dtype's tiny so its gradient is finite."""
    return torch.sqrt(torch.clamp_min((v * v).sum(dim=-1), torch.finfo(v.dtype).tiny))


def segment_distance(p: Tensor, a: Tensor, b: Tensor) -> Tensor:
    """Distance from points p [..., 2] to segments a-b ([..., 2] each, broadcast) -> [...]."""
    ab = b - a
    ap = p - a
    t = torch.clamp((ap * ab).sum(-1) / torch.clamp_min((ab * ab).sum(-1), torch.finfo(p.dtype).tiny), 0.0, 1.0)
    return safe_norm(ap - ab * t.unsqueeze(-1))


def arc_curve_distance(q: Tensor, radius: float, half_angle: float) -> Tensor:
    """Distance from q [..., 2] to the circular arc of `radius` about the origin spanning angles [-half_angle, half_angle].

    Where the polar angle of q lies in the span the nearest arc point is radial
    (| |q| - radius |); elsewhere it is the nearer end point (symmetric about x).
    """
    folded = torch.stack((q[..., 0], q[..., 1].abs()), dim=-1)
    in_span = torch.atan2(folded[..., 1], folded[..., 0]) <= half_angle
    end = torch.tensor((radius * math.cos(half_angle), radius * math.sin(half_angle)), dtype=q.dtype, device=q.device)
    return torch.where(in_span, (safe_norm(q) - radius).abs(), safe_norm(folded - end))


def _as_tensor(value, p: Tensor) -> Tensor:
    return torch.as_tensor(value, dtype=p.dtype, device=p.device)


@dataclass(frozen=True)
class Circle(Pattern):
    """Disk of `radius` metres about `centre_xy`."""

    centre_xy: Point
    radius: float

    def sdf(self, p: Tensor) -> Tensor:
        return safe_norm(p - _as_tensor(self.centre_xy, p)) - self.radius

    @property
    def bounds(self) -> Bounds:
        (x, y), r = self.centre_xy, self.radius
        return (x - r, y - r, x + r, y + r)

    @property
    def centre(self) -> Point:
        return self.centre_xy


@dataclass(frozen=True)
class Box(Pattern):
    """Rectangle of half extents `half_size` about `centre_xy`, rotated by `angle` rad (0: axis-aligned)."""

    centre_xy: Point
    half_size: Point
    angle: float = 0.0

    def sdf(self, p: Tensor) -> Tensor:
        local = p - _as_tensor(self.centre_xy, p)
        if self.angle:
            local = rotate(local, -self.angle)
        q = local.abs() - _as_tensor(self.half_size, p)
        outside = safe_norm(torch.clamp_min(q, 0.0))
        inside = torch.clamp_max(q.max(dim=-1).values, 0.0)
        return outside + inside

    @property
    def bounds(self) -> Bounds:
        c, s = abs(math.cos(self.angle)), abs(math.sin(self.angle))
        hx, hy = self.half_size
        ex, ey = c * hx + s * hy, s * hx + c * hy
        x, y = self.centre_xy
        return (x - ex, y - ey, x + ex, y + ey)

    @property
    def centre(self) -> Point:
        return self.centre_xy


@dataclass(frozen=True)
class Polygon(Pattern):
    """Simple polygon (convex or not) given by its vertices in order (either orientation, not closed).

    Phi is exact: the distance to the nearest edge, negative where the even-odd
    crossing count of a ray from p is odd.
    """

    vertices: tuple[Point, ...]

    def __post_init__(self) -> None:
        if len(self.vertices) < 3:
            raise ValueError(f"a polygon needs at least 3 vertices, found {len(self.vertices)}")
        for i, (a, b) in enumerate(zip(self.vertices, self.vertices[1:] + self.vertices[:1])):
            if a == b:
                raise ValueError(f"polygon vertices {i} and {(i + 1) % len(self.vertices)} coincide at {a}")

    def sdf(self, p: Tensor) -> Tensor:
        v = _as_tensor(self.vertices, p)  # [V, 2]
        e = torch.roll(v, -1, dims=0) - v  # edge i runs v_i -> v_{i+1}
        w = p.unsqueeze(-2) - v  # [..., V, 2]
        t = torch.clamp((w * e).sum(-1) / (e * e).sum(-1), 0.0, 1.0)
        dist = safe_norm(w - e * t.unsqueeze(-1)).min(dim=-1).values
        # edge i crosses the horizontal ray to the right of p: y_i <= p_y < y_{i+1} with p left of the edge, or the mirror case
        above_start = p[..., 1:2] >= v[:, 1]
        below_end = p[..., 1:2] < torch.roll(v[:, 1], -1)
        left_of_edge = e[:, 0] * w[..., 1] > e[:, 1] * w[..., 0]
        crossing = (above_start & below_end & left_of_edge) | (~above_start & ~below_end & ~left_of_edge)
        inside = crossing.sum(dim=-1) % 2 == 1
        return torch.where(inside, -dist, dist)

    @property
    def bounds(self) -> Bounds:
        xs, ys = [v[0] for v in self.vertices], [v[1] for v in self.vertices]
        return (min(xs), min(ys), max(xs), max(ys))


@dataclass(frozen=True)
class Capsule(Pattern):
    """Stroke of the segment a-b with round caps, `width` metres wide (radius width / 2)."""

    a: Point
    b: Point
    width: float

    def sdf(self, p: Tensor) -> Tensor:
        return segment_distance(p, _as_tensor(self.a, p), _as_tensor(self.b, p)) - self.width / 2

    @property
    def bounds(self) -> Bounds:
        r = self.width / 2
        return (min(self.a[0], self.b[0]) - r, min(self.a[1], self.b[1]) - r,
                max(self.a[0], self.b[0]) + r, max(self.a[1], self.b[1]) + r)


@dataclass(frozen=True)
class Ring(Pattern):
    """Annulus: points within width / 2 of the circle of `radius` about `centre_xy`."""

    centre_xy: Point
    radius: float
    width: float

    def sdf(self, p: Tensor) -> Tensor:
        return (safe_norm(p - _as_tensor(self.centre_xy, p)) - self.radius).abs() - self.width / 2

    @property
    def bounds(self) -> Bounds:
        (x, y), r = self.centre_xy, self.radius + self.width / 2
        return (x - r, y - r, x + r, y + r)

    @property
    def centre(self) -> Point:
        return self.centre_xy


@dataclass(frozen=True)
class Arc(Pattern):
    """Annulus sector: radii radius +- width / 2 about `centre_xy`, polar angles from `start` over `sweep` rad (CCW).

    caps="flat" is the exact sector (ends cut along radii); caps="round" is the
    stroke of the arc with round ends (a curved capsule), used for letters.
    """

    centre_xy: Point
    radius: float
    width: float
    start: float
    sweep: float
    caps: Literal["flat", "round"] = "flat"

    def __post_init__(self) -> None:
        if not 0 < self.sweep < 2 * math.pi:
            raise ValueError(f"arc sweep must lie in (0, 2 pi) rad (use a Ring for a full annulus), found {self.sweep}")
        if self.caps not in ("flat", "round"):
            raise ValueError(f"arc caps must be 'flat' or 'round', found {self.caps!r}")

    def sdf(self, p: Tensor) -> Tensor:
        half = self.sweep / 2
        # local frame: the sector is symmetric about +x
        q = rotate(p - _as_tensor(self.centre_xy, p), -(self.start + half))
        hw = self.width / 2
        if self.caps == "round":
            return arc_curve_distance(q, self.radius, half) - hw
        inner, outer = self.radius - hw, self.radius + hw
        folded = torch.stack((q[..., 0], q[..., 1].abs()), dim=-1)
        direction = torch.tensor((math.cos(half), math.sin(half)), dtype=p.dtype, device=p.device)
        to_boundary = torch.stack((
            arc_curve_distance(q, inner, half),
            arc_curve_distance(q, outer, half),
            segment_distance(folded, inner * direction, outer * direction),
        ), dim=-1).min(dim=-1).values
        r = safe_norm(q)
        inside = (torch.atan2(folded[..., 1], folded[..., 0]) < half) & (r > inner) & (r < outer)
        return torch.where(inside, -to_boundary, to_boundary)

    @property
    def bounds(self) -> Bounds:
        (x, y), r = self.centre_xy, self.radius + self.width / 2
        return (x - r, y - r, x + r, y + r)
