"""The arena as a fence around every setpoint the radio manager sends.

The planner knows the pattern, its neighbours and the obstacles, not the room:
nothing in GRF-MPPI keeps a plan inside the arena, and a worker on another host
(`--connect`) may run other code. A Crazyflie follows any setpoint it is given
(its firmware has no fence), so the radio manager, the one place every setpoint
passes, holds each one inside the mission's flight volume: the position is
clamped to the arena's box, floor and ceiling, and on each axis it was clamped
the velocity and acceleration that would carry the drone further out are
dropped, so the full-state controller stops it at the fence instead of flying
it there at speed.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from groundstation.mission import Mission

Vec3 = tuple[float, float, float]


@dataclass(frozen=True)
class Fenced:
    """A setpoint's state after the fence, and how far outside the fence its position was (0: inside)."""

    position: Vec3
    velocity: Vec3
    acceleration: Vec3
    outside_m: float


@dataclass(frozen=True)
class Geofence:
    """The flight volume: low and high corners, m."""

    low: Vec3
    high: Vec3

    @classmethod
    def of(cls, mission: Mission) -> Geofence:
        xmin, ymin, xmax, ymax = mission.arena.box
        return cls((xmin, ymin, mission.arena.floor), (xmax, ymax, mission.arena.ceiling))

    def hold(self, position: Vec3, velocity: Vec3 = (0.0, 0.0, 0.0), acceleration: Vec3 = (0.0, 0.0, 0.0)) -> Fenced:
        """`position` clamped to the volume, with the velocity and acceleration that point further out dropped
        (a goal or a position without feedforward: leave them out)."""
        p, v, a, gap = [], [], [], []
        for x, vx, ax, lo, hi in zip(map(float, position), map(float, velocity), map(float, acceleration),
                                     self.low, self.high):
            inside = min(max(x, lo), hi)
            # the side the position crossed: +1 above hi, -1 below lo, 0 inside
            side = (x > hi) - (x < lo)
            p.append(inside)
            v.append(0.0 if side * vx > 0 else vx)
            a.append(0.0 if side * ax > 0 else ax)
            gap.append(x - inside)
        return Fenced(tuple(p), tuple(v), tuple(a), math.hypot(*gap))  # type: ignore[arg-type]
