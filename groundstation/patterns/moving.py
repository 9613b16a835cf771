"""Patterns that travel: a centre c(t) along a polyline at a speed, and waypoint arrival (paper, Dynamic Pattern Adaptation).

A moving pattern is Phi_t(p) = Phi(p - c(t)) (`pattern.translated(c(t))`); this module gives c(t)
for a mission phase's `path` and `speed`, the shift of the pattern over a planning horizon
(what the planner's `PlanningContext.pattern_shift` takes, so that rollout step k is scored
against the pattern where it will be then), and the latch that fires a phase's waypoint
trigger once, when the centre arrives.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass, field

import torch
from torch import Tensor

Point = tuple[float, float]


@dataclass(frozen=True)
class PathMotion:
    """The centre moves from path[0] through every point to path[-1] at `speed` m/s, then stays there.

    path: at least two points (m), consecutive points distinct; speed > 0 (m/s).
    """

    path: tuple[Point, ...]
    speed: float
    _cumulative: tuple[float, ...] = field(init=False, repr=False, compare=False)

    def __post_init__(self) -> None:
        path = tuple((float(x), float(y)) for x, y in self.path)
        if len(path) < 2:
            raise ValueError(f"a path needs at least 2 points, found {len(path)}")
        if not (self.speed > 0 and math.isfinite(self.speed)):
            raise ValueError(f"speed must be a positive finite number (m/s), found {self.speed}")
        lengths = [math.dist(a, b) for a, b in zip(path, path[1:])]
        if min(lengths) == 0:
            raise ValueError(f"path point {lengths.index(0) + 1} repeats the one before it")
        cumulative = [0.0]
        for length in lengths:
            cumulative.append(cumulative[-1] + length)
        object.__setattr__(self, "path", path)
        object.__setattr__(self, "_cumulative", tuple(cumulative))

    @property
    def length(self) -> float:
        """Length of the polyline (m)."""
        return self._cumulative[-1]

    @property
    def duration(self) -> float:
        """Time the centre takes from the first point to the last (s)."""
        return self.length / self.speed

    def centre(self, t: float) -> Point:
        """c(t) (m) at t seconds after the start: path[0] for t <= 0, path[-1] from `duration` on."""
        s = min(max(t, 0.0) * self.speed, self.length)
        k = max(i for i, c in enumerate(self._cumulative[:-1]) if c <= s)
        (x0, y0), (x1, y1) = self.path[k], self.path[k + 1]
        f = (s - self._cumulative[k]) / (self._cumulative[k + 1] - self._cumulative[k])
        return (x0 + f * (x1 - x0), y0 + f * (y1 - y0))

    def arrived(self, t: float) -> bool:
        """Whether the centre has reached the last point at t seconds."""
        return t * self.speed >= self.length


def horizon_shift(centres: Tensor, step: int, horizon: int) -> Tensor:
    """c(t_{step+k}) - c(t_step) for k = 1..H: centres [T, 2] (m, one per step) -> [H, 2] m.

    Steps beyond the last centre repeat it (the pattern stops where its schedule ends).
    """
    index = torch.arange(step + 1, step + horizon + 1, device=centres.device).clamp_max(centres.shape[0] - 1)
    return centres[index] - centres[step]


class WaypointArrival:
    """The waypoint trigger of one phase: `update(centre)` is True exactly once, when the centre arrives.

    Arrival is the centre within `tolerance` metres of the waypoint. A centre that jumps past
    it in one update (a coarse step) also counts: its move crossed the tolerance disk.
    """

    def __init__(self, waypoint: Sequence[float], tolerance: float = 1e-6) -> None:
        if not tolerance >= 0:
            raise ValueError(f"tolerance must be >= 0 (m), found {tolerance}")
        self.waypoint = (float(waypoint[0]), float(waypoint[1]))
        self.tolerance = tolerance
        self.fired = False
        self._last: Point | None = None

    def update(self, centre: Sequence[float]) -> bool:
        """Feed the centre now (m); True on the first arrival, False before and ever after."""
        here = (float(centre[0]), float(centre[1]))
        last, self._last = self._last, here
        if self.fired:
            return False
        self.fired = _segment_distance(last or here, here, self.waypoint) <= self.tolerance
        return self.fired


def _segment_distance(a: Point, b: Point, p: Point) -> float:
    """Distance (m) from p to the segment a-b."""
    (ax, ay), (bx, by), (px, py) = a, b, p
    dx, dy = bx - ax, by - ay
    span = dx * dx + dy * dy
    f = 0.0 if span == 0 else min(1.0, max(0.0, ((px - ax) * dx + (py - ay) * dy) / span))
    return math.hypot(ax + f * dx - px, ay + f * dy - py)
