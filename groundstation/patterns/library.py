"""The named shapes of the pattern library, each built at size 1 about the origin.

Proportions are fixed (EVALUATION.md, Pattern sizing) so that no shape is made
easier by fattening it: letters, the digit 8 and V are strokes of width 0.2 x
their height; the star has 5 points with inner radius 0.5 x outer radius.
`size` means the height for letters, 8 and V; the diameter of the circle; the
side of the square and of the (equilateral) triangle; the tip-to-tip diameter
of the star; the length of the line (a bar 0.1 x its length wide).

Strokes keep their centre lines within y in [-0.4, 0.4], so a letter spans
exactly y in [-0.5, 0.5]: its height is 1.
"""

from __future__ import annotations

import math
from typing import Callable

from dataclasses import dataclass

from torch import Tensor

from groundstation.patterns.pattern import Bounds, Outline, Pattern, union
from groundstation.patterns.primitives import Arc, Box, Capsule, Circle, Polygon, Ring

STROKE = 0.2  # stroke width as a fraction of a letter's height (EVALUATION.md)
STAR_INNER_RATIO = 0.5
LINE_WIDTH_RATIO = 0.1


def _stroke(a: tuple[float, float], b: tuple[float, float]) -> Capsule:
    return Capsule(a, b, STROKE)


def _arc(centre: tuple[float, float], radius: float, start_deg: float, sweep_deg: float) -> Arc:
    return Arc(centre, radius, STROKE, math.radians(start_deg), math.radians(sweep_deg), caps="round")


def letter_a() -> Pattern:
    # legs meet at the apex; the crossbar sits low so the counter (hole) is a clear triangle
    apex, left, right = (0.0, 0.4), (-0.36, -0.4), (0.36, -0.4)
    bar_y = -0.15
    bar_x = 0.36 * (0.4 - bar_y) / 0.8
    return union(_stroke(left, apex), _stroke(right, apex), _stroke((-bar_x, bar_y), (bar_x, bar_y)))


def letter_e() -> Pattern:
    stem = Box((-0.225, 0.0), (0.1, 0.5))
    top = Box((0.0, 0.4), (0.325, 0.1))
    middle = Box((-0.025, 0.0), (0.3, 0.1))
    bottom = Box((0.0, -0.4), (0.325, 0.1))
    return union(stem, top, middle, bottom)


def letter_r() -> Pattern:
    stem = Box((-0.25, 0.0), (0.1, 0.5))
    # the bars' round ends lie on the arc's centre line, inside its band: no seam crosses the stroke
    bowl_top = _stroke((-0.25, 0.4), (0.05, 0.4))
    bowl_bottom = _stroke((-0.25, 0.0), (0.05, 0.0))
    bowl = Arc((0.05, 0.2), 0.2, STROKE, -math.pi / 2, math.pi, caps="flat")
    leg = _stroke((0.0, 0.0), (0.25, -0.4))
    return union(stem, bowl_top, bowl_bottom, bowl, leg)


def letter_o() -> Pattern:
    # the outline of a stadium: one exact SDF, no seams between parts
    return Outline(Capsule((0.0, -0.15), (0.0, 0.15), 0.5), STROKE)


def letter_s() -> Pattern:
    upper = _arc((0.0, 0.2), 0.2, 30.0, 240.0)
    lower = _arc((0.0, -0.2), 0.2, 210.0, 240.0)
    return union(upper, lower)


def letter_y() -> Pattern:
    fork = (0.0, 0.0)
    return union(_stroke((-0.3, 0.4), fork), _stroke((0.3, 0.4), fork), _stroke(fork, (0.0, -0.4)))


def letter_u() -> Pattern:
    left = _stroke((-0.25, 0.4), (-0.25, -0.15))
    right = _stroke((0.25, 0.4), (0.25, -0.15))
    bottom = Arc((0.0, -0.15), 0.25, STROKE, math.pi, math.pi, caps="flat")
    return union(left, right, bottom)


def letter_v() -> Pattern:
    tip = (0.0, -0.4)
    return union(_stroke((-0.32, 0.4), tip), _stroke((0.32, 0.4), tip))


def digit_8() -> Pattern:
    return union(Ring((0.0, 0.2), 0.2, STROKE), Ring((0.0, -0.2), 0.2, STROKE))


def circle() -> Pattern:
    return Circle((0.0, 0.0), 0.5)


def square() -> Pattern:
    return Box((0.0, 0.0), (0.5, 0.5))


def star() -> Pattern:
    outer, inner = 0.5, 0.5 * STAR_INNER_RATIO
    vertices = []
    for k in range(10):
        r = outer if k % 2 == 0 else inner
        angle = math.pi / 2 + k * math.pi / 5  # first point straight up
        vertices.append((r * math.cos(angle), r * math.sin(angle)))
    return Polygon(tuple(vertices))


def line() -> Pattern:
    return Box((0.0, 0.0), (0.5, 0.5 * LINE_WIDTH_RATIO))


def triangle() -> Pattern:
    r = 1 / math.sqrt(3)  # circumradius of the unit-side equilateral triangle, centred on its centroid
    return Polygon(tuple((r * math.cos(math.radians(a)), r * math.sin(math.radians(a))) for a in (90.0, 210.0, 330.0)))


_BUILDERS: dict[str, Callable[[], Pattern]] = {
    "A": letter_a, "E": letter_e, "R": letter_r, "O": letter_o, "S": letter_s, "Y": letter_y, "U": letter_u,
    "V": letter_v, "8": digit_8,
    "circle": circle, "square": square, "star": star, "line": line, "triangle": triangle,
}

LIBRARY_NAMES: tuple[str, ...] = tuple(_BUILDERS)
"""Canonical names of the library shapes (lookups are case-insensitive)."""

SIZE_MEANING: dict[str, str] = {
    **{name: "height" for name in ("A", "E", "R", "O", "S", "Y", "U", "V", "8")},
    "circle": "diameter", "square": "side", "star": "tip-to-tip diameter", "line": "length", "triangle": "side",
}

_BY_FOLDED_NAME = {name.casefold(): name for name in LIBRARY_NAMES}


def canonical_name(name: str) -> str | None:
    """The library's spelling of `name` ("a" -> "A", "Circle" -> "circle"), or None if it is not a library shape."""
    return _BY_FOLDED_NAME.get(name.strip().casefold())


@dataclass(frozen=True)
class LibraryShape(Pattern):
    """A library shape at size 1; its centre is the origin of its frame (the letter's middle, the star's centroid)."""

    name: str
    shape: Pattern

    def sdf(self, p: Tensor) -> Tensor:
        return self.shape.sdf(p)

    @property
    def bounds(self) -> Bounds:
        return self.shape.bounds

    @property
    def centre(self) -> tuple[float, float]:
        return (0.0, 0.0)


def library_shape(name: str) -> LibraryShape:
    """The library shape `name` (case-insensitive) at size 1, centred on the origin; KeyError if unknown."""
    canonical = canonical_name(name)
    if canonical is None:
        raise KeyError(f"unknown shape {name!r}; library: {', '.join(LIBRARY_NAMES)}")
    return LibraryShape(canonical, _BUILDERS[canonical]())
