"""High-level commander trajectories: one segment from the current state to a goal.

The firmware's planner (planner.c, piecewise_plan_7th_order_no_jerk) joins the
current position, velocity and acceleration to a goal at rest with a 7th-order
polynomial per axis: position, velocity, acceleration and jerk are continuous at
both ends (jerk 0 at the start, velocity, acceleration and jerk 0 at the end).
GO_TO with `linear` uses a straight line at constant speed instead. Yaw is
interpolated the same way along the shortest angle.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

Vec3 = tuple[float, float, float]

# End conditions of the normalised polynomial x(tau) = sum c_k tau^k, tau in [0, 1]:
# rows are x(1), x'(1), x''(1), x'''(1) as linear functions of c4..c7.
_END = np.array([[1, 1, 1, 1], [4, 5, 6, 7], [12, 20, 30, 42], [24, 60, 120, 210]], dtype=float)
_END_INV = np.linalg.inv(_END)


def _poly7(p0: float, v0: float, a0: float, p1: float, duration: float) -> tuple[float, ...]:
    """Coefficients c0..c7 in normalised time for start (p0, v0, a0, jerk 0) and end (p1 at rest)."""
    c0, c1, c2 = p0, v0 * duration, 0.5 * a0 * duration**2
    rhs = np.array([p1 - (c0 + c1 + c2), -(c1 + 2 * c2), -2 * c2, 0.0])
    return (c0, c1, c2, 0.0, *(float(c) for c in _END_INV @ rhs))


def _eval(c: tuple[float, ...], tau: float, duration: float) -> tuple[float, float, float]:
    """Position, velocity, acceleration (time derivatives) of the normalised polynomial at tau."""
    p = v = a = 0.0
    for k in range(7, -1, -1):
        p = p * tau + c[k]
    for k in range(7, 0, -1):
        v = v * tau + k * c[k]
    for k in range(7, 1, -1):
        a = a * tau + k * (k - 1) * c[k]
    return p, v / duration, a / duration**2


def wrap_angle(angle: float) -> float:
    """Angle in (-pi, pi]."""
    return math.atan2(math.sin(angle), math.cos(angle))


@dataclass(frozen=True)
class Reference:
    """What the position controller tracks at one instant: m, m/s, m/s^2, rad."""

    position: Vec3
    velocity: Vec3
    acceleration: Vec3
    yaw: float


class Segment:
    """One trajectory from (p0, v0, a0, yaw0) at t0 to (p1, yaw1) at rest at t0 + duration."""

    def __init__(
        self,
        t0: float,
        duration: float,
        start: Reference,
        goal: Vec3,
        goal_yaw: float,
        *,
        linear: bool = False,
    ) -> None:
        self.t0 = t0
        self.duration = duration
        self.goal = goal
        self.goal_yaw = goal_yaw
        self.linear = linear
        self._start = start
        yaw1 = start.yaw + wrap_angle(goal_yaw - start.yaw)
        if linear:
            self._coeffs = None
        else:
            self._coeffs = [
                _poly7(start.position[i], start.velocity[i], start.acceleration[i], goal[i], duration) for i in range(3)
            ]
        self._yaw = _poly7(start.yaw, 0.0, 0.0, yaw1, duration)

    @property
    def t_end(self) -> float:
        return self.t0 + self.duration

    def finished(self, t: float) -> bool:
        return t >= self.t_end

    def at(self, t: float) -> Reference:
        """The reference at time t (held at the goal after the end)."""
        tau = min(max((t - self.t0) / self.duration, 0.0), 1.0)
        yaw = wrap_angle(_eval(self._yaw, tau, self.duration)[0])
        if tau >= 1.0:
            return Reference(self.goal, (0.0, 0.0, 0.0), (0.0, 0.0, 0.0), wrap_angle(self.goal_yaw))
        if self._coeffs is None:
            p0 = self._start.position
            vel = tuple((self.goal[i] - p0[i]) / self.duration for i in range(3))
            pos = tuple(p0[i] + (self.goal[i] - p0[i]) * tau for i in range(3))
            return Reference(pos, vel, (0.0, 0.0, 0.0), yaw)  # type: ignore[arg-type]
        pva = [_eval(c, tau, self.duration) for c in self._coeffs]
        return Reference(
            (pva[0][0], pva[1][0], pva[2][0]),
            (pva[0][1], pva[1][1], pva[2][1]),
            (pva[0][2], pva[1][2], pva[2][2]),
            yaw,
        )
