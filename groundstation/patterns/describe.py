"""Patterns from plain data (what a mission file holds), built by one function: build_pattern.

A description is a shape name ("A") or a mapping with exactly one of
  name: a library shape (case-insensitive)       polygon: [[x, y], ...] metres, a simple polygon
  union: [description, ...]                      intersection: [description, ...]
and optionally
  size: metres (named shapes only; see library.SIZE_MEANING)   area: m^2 (lattice-measured)
  scale: factor (about the node's own origin)                  rotation: degrees CCW
  centre: [x, y] metres (translation, applied last)
A node applies, in order: rotation, sizing (size / area / scale), translation
to centre. At the top level, a node with no size, area or scale is sized to
agents x area_per_agent (EVALUATION.md, Pattern sizing); nested nodes keep
their own geometry (a named part without a size has size 1).
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from typing import Any

from groundstation.errors import InputError
from groundstation.patterns.lattice import DEFAULT_SPACING, pattern_area, sized_to_area
from groundstation.patterns.library import LIBRARY_NAMES, canonical_name, library_shape
from groundstation.patterns.pattern import Pattern, intersection, union
from groundstation.patterns.primitives import Polygon

KINDS = ("name", "polygon", "union", "intersection")
MODIFIERS = ("centre", "size", "area", "scale", "rotation")
ALLOWED_KEYS = KINDS + MODIFIERS


def build_pattern(desc: Mapping[str, Any] | str, *, agents: int | None = None, area_per_agent: float = 0.6,
                  where: str = "pattern") -> Pattern:
    """The Pattern a description gives (see the module docstring for the format).

    agents, area_per_agent: a top-level node without size, area or scale gets
    area = agents x area_per_agent m^2 (the nearest area on the 0.05 m lattice; see lattice.sized_to_area).
    Raises InputError naming the field path, e.g. "pattern.union[1].size: expected a positive number, found -3".
    """
    if agents is not None and (isinstance(agents, bool) or not isinstance(agents, int) or agents <= 0):
        raise InputError(f"expected a positive whole number of agents, found {agents!r}", where="agents")
    if not _is_positive_number(area_per_agent):
        raise InputError(f"expected a positive number, found {area_per_agent!r}", where="area_per_agent")
    pattern = _build(_as_mapping(desc, where), where, top=True,
                     default_area=agents * area_per_agent if agents is not None else None)
    try:  # an intersection of disjoint shapes, or a shape scaled below the lattice: nothing to form
        area = pattern_area(pattern, DEFAULT_SPACING)
    except ValueError as exc:  # too large to sample
        raise InputError(str(exc), where=where) from None
    if area == 0:
        raise InputError(f"the pattern is empty: no point of the {DEFAULT_SPACING:g} m lattice lies inside it",
                         where=where)
    return pattern


def _as_mapping(desc: Any, where: str) -> Mapping[str, Any]:
    if isinstance(desc, str):
        return {"name": desc}
    if not isinstance(desc, Mapping):
        raise InputError(f"expected a shape name or a mapping, found {_show(desc)}", where=where)
    return desc


def _build(desc: Mapping[str, Any], where: str, *, top: bool = False, default_area: float | None = None) -> Pattern:
    unknown = [key for key in desc if key not in ALLOWED_KEYS]
    if unknown:
        raise InputError(f"unknown key {unknown[0]!r}; allowed keys: {', '.join(ALLOWED_KEYS)}", where=where)
    kinds = [key for key in KINDS if key in desc]
    if len(kinds) != 1:
        found = f"found {', '.join(kinds)}" if kinds else "found none"
        raise InputError(f"expected exactly one of {', '.join(KINDS)}; {found}", where=where)
    kind = kinds[0]
    sizings = [key for key in ("size", "area", "scale") if key in desc]
    if len(sizings) > 1:
        raise InputError(f"give at most one of size, area, scale; found {', '.join(sizings)}", where=where)
    if "size" in desc and kind != "name":
        raise InputError(f"size applies to named shapes only; for a {kind}, give area or scale", where=f"{where}.size")
    if top and not sizings:
        if default_area is not None:
            desc = {**desc, "area": default_area}
        elif kind == "name":
            raise InputError("give size or area (or the number of agents, which sizes it to agents x area_per_agent)", where=where)

    shape = _shape(kind, desc[kind], f"{where}.{kind}")
    if "rotation" in desc:
        shape = shape.rotated(math.radians(_number(desc["rotation"], f"{where}.rotation")))
    if "centre" in desc:
        shape = shape.translated(_point(desc["centre"], f"{where}.centre"))
    if "size" in desc:
        shape = shape.scaled(_positive(desc["size"], f"{where}.size"))
    elif "scale" in desc:
        shape = shape.scaled(_positive(desc["scale"], f"{where}.scale"))
    elif "area" in desc:
        area = _positive(desc["area"], f"{where}.area")
        try:
            shape = sized_to_area(shape, area, DEFAULT_SPACING)
        except ValueError as exc:
            raise InputError(str(exc), where=f"{where}.area") from None
    return shape


def _shape(kind: str, value: Any, where: str) -> Pattern:
    if kind == "name":
        if not isinstance(value, str):
            raise InputError(f"expected a shape name, found {_show(value)}", where=where)
        if canonical_name(value) is None:
            raise InputError(f"unknown shape {value!r}; library: {', '.join(LIBRARY_NAMES)}", where=where)
        return library_shape(value)
    if kind == "polygon":
        return _polygon(value, where)
    if isinstance(value, (str, bytes)) or not isinstance(value, Sequence) or not value:
        raise InputError(f"expected a non-empty list of pattern descriptions, found {_show(value)}", where=where)
    parts = [_build(_as_mapping(part, f"{where}[{i}]"), f"{where}[{i}]") for i, part in enumerate(value)]
    return union(*parts) if kind == "union" else intersection(*parts)


def _polygon(value: Any, where: str) -> Polygon:
    if isinstance(value, (str, bytes)) or not isinstance(value, Sequence):
        raise InputError(f"expected a list of [x, y] vertices, found {_show(value)}", where=where)
    vertices = [_point(v, f"{where}[{i}]") for i, v in enumerate(value)]
    if len(vertices) > 3 and vertices[0] == vertices[-1]:
        vertices.pop()  # a closed ring repeats its first vertex
    if len(vertices) < 3:
        raise InputError(f"expected at least 3 vertices, found {len(vertices)}", where=where)
    for i in range(len(vertices)):
        if vertices[i] == vertices[(i + 1) % len(vertices)]:
            raise InputError(f"vertex repeats the one before it: {list(vertices[i])}", where=f"{where}[{(i + 1) % len(vertices)}]")
    crossing = _first_self_intersection(vertices)
    if crossing is not None:
        raise InputError(f"the polygon is not simple: edges {crossing[0]} and {crossing[1]} cross", where=where)
    if abs(_signed_area(vertices)) < 1e-12:
        raise InputError("the polygon has no area", where=where)
    return Polygon(tuple(vertices))


def _signed_area(v: list[tuple[float, float]]) -> float:
    return 0.5 * sum(v[i][0] * v[(i + 1) % len(v)][1] - v[(i + 1) % len(v)][0] * v[i][1] for i in range(len(v)))


def _first_self_intersection(v: list[tuple[float, float]]) -> tuple[int, int] | None:
    """Indices of two non-adjacent edges that touch or cross (edge i runs v_i -> v_{i+1}), or None."""
    n = len(v)

    def orient(a, b, c) -> float:
        return (b[0] - a[0]) * (c[1] - a[1]) - (b[1] - a[1]) * (c[0] - a[0])

    def on_segment(a, b, c) -> bool:  # c collinear with a-b: is it within the segment's box?
        return min(a[0], b[0]) <= c[0] <= max(a[0], b[0]) and min(a[1], b[1]) <= c[1] <= max(a[1], b[1])

    def touch(a, b, c, d) -> bool:
        o1, o2, o3, o4 = orient(a, b, c), orient(a, b, d), orient(c, d, a), orient(c, d, b)
        if (o1 > 0) != (o2 > 0) and (o3 > 0) != (o4 > 0) and 0 not in (o1, o2, o3, o4):
            return True
        return any(o == 0 and on_segment(p, q, r) for o, p, q, r in
                   ((o1, a, b, c), (o2, a, b, d), (o3, c, d, a), (o4, c, d, b)))

    for i in range(n):
        for j in range(i + 1, n):
            if j == i + 1 or (i == 0 and j == n - 1):
                continue  # adjacent edges share a vertex
            if touch(v[i], v[(i + 1) % n], v[j], v[(j + 1) % n]):
                return (i, j)
    # adjacent edges folding back onto each other
    for i in range(n):
        a, b, c = v[i - 1], v[i], v[(i + 1) % n]
        if orient(a, b, c) == 0 and (b[0] - a[0]) * (c[0] - b[0]) + (b[1] - a[1]) * (c[1] - b[1]) < 0:
            return ((i - 1) % n, i)
    return None


def _is_positive_number(value: Any) -> bool:
    return isinstance(value, (int, float)) and not isinstance(value, bool) and math.isfinite(value) and value > 0


def _number(value: Any, where: str) -> float:
    if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value):
        raise InputError(f"expected a number, found {_show(value)}", where=where)
    return float(value)


def _positive(value: Any, where: str) -> float:
    if not _is_positive_number(value):
        raise InputError(f"expected a positive number, found {_show(value)}", where=where)
    return float(value)


def _point(value: Any, where: str) -> tuple[float, float]:
    if isinstance(value, (str, bytes)) or not isinstance(value, Sequence) or len(value) != 2:
        raise InputError(f"expected [x, y] in metres, found {_show(value)}", where=where)
    return (_number(value[0], f"{where}[0]"), _number(value[1], f"{where}[1]"))


def _show(value: Any) -> str:
    text = repr(value)
    return text if len(text) <= 60 else text[:57] + "..."
