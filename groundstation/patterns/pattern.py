"""The Pattern type and its compositions: rigid placement, uniform scaling, union, intersection.

A pattern is a region R of the plane given by its signed distance function Phi
(paper eq:sdf_def): negative inside, positive outside, |Phi| the distance to the
boundary. Patterns are immutable and hashable, so derived quantities such as the
lattice area can be cached per pattern.
"""

from __future__ import annotations

import math
from abc import ABC, abstractmethod
from dataclasses import dataclass
from typing import Sequence

import torch
from torch import Tensor

Bounds = tuple[float, float, float, float]


class Pattern(ABC):
    """A planar region given by its signed distance function (metres, negative inside)."""

    @abstractmethod
    def sdf(self, p: Tensor) -> Tensor:
        """Signed distance Phi(p) (paper eq:sdf_def).

        p: [..., 2] positions in metres, any leading dims, any float dtype and device.
        Returns [...] in metres, same dtype and device; negative inside the region.
        """

    @property
    @abstractmethod
    def bounds(self) -> Bounds:
        """(xmin, ymin, xmax, ymax) in metres: a box that contains the region."""

    @property
    def centre(self) -> tuple[float, float]:
        """A representative centre in metres (the middle of the bounds unless a shape knows better)."""
        xmin, ymin, xmax, ymax = self.bounds
        return ((xmin + xmax) / 2, (ymin + ymax) / 2)

    def translated(self, offset: Sequence[float]) -> Pattern:
        """The pattern moved by offset (x, y) metres; a moving pattern Phi_t(p) = Phi(p - c_t) is `translated(c_t)`."""
        return Transformed(self).translated(offset)

    def rotated(self, angle_rad: float) -> Pattern:
        """The pattern rotated counter-clockwise about the origin of its own frame (before its translation)."""
        return Transformed(self).rotated(angle_rad)

    def scaled(self, s: float) -> Pattern:
        """Uniform scaling about the origin of its own frame: Phi_s(p) = s Phi(p / s) (paper, Dynamic Pattern Adaptation)."""
        return Transformed(self).scaled(s)


def rotate(p: Tensor, angle_rad: float) -> Tensor:
    """p [..., 2] rotated counter-clockwise by angle_rad -> [..., 2]."""
    c, s = math.cos(angle_rad), math.sin(angle_rad)
    x, y = p[..., 0], p[..., 1]
    return torch.stack((c * x - s * y, s * x + c * y), dim=-1)


@dataclass(frozen=True)
class Transformed(Pattern):
    """base placed by a similarity: world = offset + scale * R(angle) * local.

    Phi(p) = scale * Phi_base(R(-angle) (p - offset) / scale), which keeps Phi a
    true distance (a similarity scales every distance by `scale`).
    """

    base: Pattern
    offset: tuple[float, float] = (0.0, 0.0)
    angle: float = 0.0
    scale: float = 1.0

    def __post_init__(self) -> None:
        if not (self.scale > 0 and math.isfinite(self.scale)):
            raise ValueError(f"scale must be a positive finite number, found {self.scale}")

    def sdf(self, p: Tensor) -> Tensor:
        offset = torch.as_tensor(self.offset, dtype=p.dtype, device=p.device)
        local = rotate(p - offset, -self.angle) / self.scale
        return self.scale * self.base.sdf(local)

    def to_world(self, x: float, y: float) -> tuple[float, float]:
        c, s = math.cos(self.angle), math.sin(self.angle)
        return (self.offset[0] + self.scale * (c * x - s * y), self.offset[1] + self.scale * (s * x + c * y))

    @property
    def bounds(self) -> Bounds:
        xmin, ymin, xmax, ymax = self.base.bounds
        corners = [self.to_world(x, y) for x in (xmin, xmax) for y in (ymin, ymax)]
        xs, ys = [c[0] for c in corners], [c[1] for c in corners]
        return (min(xs), min(ys), max(xs), max(ys))

    @property
    def centre(self) -> tuple[float, float]:
        return self.to_world(*self.base.centre)

    def translated(self, offset: Sequence[float]) -> Pattern:
        dx, dy = (float(v) for v in offset)
        return Transformed(self.base, (self.offset[0] + dx, self.offset[1] + dy), self.angle, self.scale)

    def rotated(self, angle_rad: float) -> Pattern:
        return Transformed(self.base, self.offset, self.angle + float(angle_rad), self.scale)

    def scaled(self, s: float) -> Pattern:
        return Transformed(self.base, self.offset, self.angle, self.scale * float(s))


@dataclass(frozen=True)
class Union(Pattern):
    """Region R_1 u ... u R_m: Phi = min_j Phi_j (paper, Signed Distance Function for Pattern Representation)."""

    parts: tuple[Pattern, ...]

    def __post_init__(self) -> None:
        if not self.parts:
            raise ValueError("a union needs at least one part")

    def sdf(self, p: Tensor) -> Tensor:
        # .min(dim) sends the gradient to one active part, so |grad Phi| stays 1 on ties
        return torch.stack([part.sdf(p) for part in self.parts], dim=-1).min(dim=-1).values

    @property
    def bounds(self) -> Bounds:
        boxes = [part.bounds for part in self.parts]
        return (min(b[0] for b in boxes), min(b[1] for b in boxes), max(b[2] for b in boxes), max(b[3] for b in boxes))


@dataclass(frozen=True)
class Intersection(Pattern):
    """Region R_1 n ... n R_m: Phi = max_j Phi_j (paper, Signed Distance Function for Pattern Representation)."""

    parts: tuple[Pattern, ...]

    def __post_init__(self) -> None:
        if not self.parts:
            raise ValueError("an intersection needs at least one part")

    def sdf(self, p: Tensor) -> Tensor:
        return torch.stack([part.sdf(p) for part in self.parts], dim=-1).max(dim=-1).values

    @property
    def bounds(self) -> Bounds:
        boxes = [part.bounds for part in self.parts]
        xmin, ymin = max(b[0] for b in boxes), max(b[1] for b in boxes)
        xmax, ymax = min(b[2] for b in boxes), min(b[3] for b in boxes)
        # disjoint parts: an empty region still needs a valid (degenerate) box
        return (xmin, ymin, max(xmin, xmax), max(ymin, ymax))


@dataclass(frozen=True)
class Outline(Pattern):
    """The band of points within width / 2 of base's boundary: Phi = |Phi_base| - width / 2 (exact where Phi_base is)."""

    base: Pattern
    width: float

    def sdf(self, p: Tensor) -> Tensor:
        return self.base.sdf(p).abs() - self.width / 2

    @property
    def bounds(self) -> Bounds:
        xmin, ymin, xmax, ymax = self.base.bounds
        h = self.width / 2
        return (xmin - h, ymin - h, xmax + h, ymax + h)

    @property
    def centre(self) -> tuple[float, float]:
        return self.base.centre


def union(*parts: Pattern) -> Pattern:
    """Union of the parts (Phi = min); one part is returned as it is."""
    return parts[0] if len(parts) == 1 else Union(tuple(parts))


def intersection(*parts: Pattern) -> Pattern:
    """Intersection of the parts (Phi = max); one part is returned as it is."""
    return parts[0] if len(parts) == 1 else Intersection(tuple(parts))


def moving_sdf(pattern: Pattern, p: Tensor, centre_t: Tensor) -> Tensor:
    """Moving pattern Phi_t(p) = Phi(p - c_t) (paper, Dynamic Pattern Adaptation).

    p: [..., 2] metres; centre_t: [..., 2] displacement of the pattern at each time,
    broadcast against p (e.g. p [T, N, 2] with centre_t [T, 1, 2]). Returns [...].
    """
    return pattern.sdf(p - centre_t.to(dtype=p.dtype, device=p.device))
