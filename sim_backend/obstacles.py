"""Obstacles of the arena: vertical cylinders (circles in the ground plane), static or moving sinusoidally.

The paper's dynamic obstacles (Simulation, "Mixed" and "Dynamic" environments)
oscillate along a line: p(t) = centre + amplitude * sin(omega t + phase) * direction,
with peak speeds 0.7-1.0 m/s (peak speed = amplitude * omega).
"""

from __future__ import annotations

import math
import random
from dataclasses import dataclass

from groundstation.errors import InputError

Vec2 = tuple[float, float]


def _check_positive(value: float, where: str) -> None:
    if not (isinstance(value, (int, float)) and math.isfinite(value) and value > 0):
        raise InputError(f"expected a positive number, found {value!r}", where=where)


def _check_point(value: object, where: str) -> Vec2:
    numbers = isinstance(value, (tuple, list)) and all(isinstance(v, (int, float)) and math.isfinite(v) for v in value)
    if not (numbers and len(value) == 2):
        raise InputError(f"expected [x, y] in metres, found {value!r}", where=where)
    return (float(value[0]), float(value[1]))


@dataclass(frozen=True)
class StaticObstacle:
    """A circle of `radius` m at `centre` (x, y) m."""

    name: str
    centre: Vec2
    radius: float

    def __post_init__(self) -> None:
        object.__setattr__(self, "centre", _check_point(self.centre, f"obstacles.{self.name}.centre"))
        _check_positive(self.radius, f"obstacles.{self.name}.radius")

    moving = False

    def position(self, t: float) -> Vec2:
        return self.centre

    def velocity(self, t: float) -> Vec2:
        return (0.0, 0.0)


@dataclass(frozen=True)
class SinusoidalObstacle:
    """A circle moving along unit `direction`: centre + amplitude sin(omega t + phase) direction.

    amplitude m, omega rad/s, phase rad; the direction is normalised on construction.
    """

    name: str
    centre: Vec2
    radius: float
    direction: Vec2
    amplitude: float
    omega: float
    phase: float = 0.0

    moving = True

    def __post_init__(self) -> None:
        where = f"obstacles.{self.name}"
        object.__setattr__(self, "centre", _check_point(self.centre, f"{where}.centre"))
        _check_positive(self.radius, f"{where}.radius")
        _check_positive(self.amplitude, f"{where}.amplitude")
        _check_positive(self.omega, f"{where}.omega")
        dx, dy = _check_point(self.direction, f"{where}.direction")
        norm = math.hypot(dx, dy)
        if norm == 0:
            raise InputError("direction must be a non-zero vector", where=f"{where}.direction")
        object.__setattr__(self, "direction", (dx / norm, dy / norm))

    @classmethod
    def with_peak_speed(
        cls, name: str, centre: Vec2, radius: float, direction: Vec2, amplitude: float, peak_speed: float, phase: float = 0.0
    ) -> SinusoidalObstacle:
        """The obstacle whose fastest speed (through the centre) is `peak_speed` m/s."""
        _check_positive(peak_speed, f"obstacles.{name}.peak_speed")
        _check_positive(amplitude, f"obstacles.{name}.amplitude")
        return cls(name, centre, radius, direction, amplitude, peak_speed / amplitude, phase)

    @classmethod
    def random(
        cls,
        rng: random.Random,
        name: str,
        centre: Vec2,
        radius: float,
        *,
        amplitude: float = 1.5,
        speed_range: tuple[float, float] = (0.7, 1.0),
    ) -> SinusoidalObstacle:
        """A random heading, phase and peak speed in `speed_range` (the paper's 0.7-1.0 m/s by default)."""
        heading = rng.uniform(0.0, math.pi)
        speed = rng.uniform(*speed_range)
        return cls.with_peak_speed(
            name, centre, radius, (math.cos(heading), math.sin(heading)), amplitude, speed, rng.uniform(0.0, 2 * math.pi)
        )

    @property
    def peak_speed(self) -> float:
        return self.amplitude * self.omega

    def position(self, t: float) -> Vec2:
        s = self.amplitude * math.sin(self.omega * t + self.phase)
        return (self.centre[0] + s * self.direction[0], self.centre[1] + s * self.direction[1])

    def velocity(self, t: float) -> Vec2:
        s = self.amplitude * self.omega * math.cos(self.omega * t + self.phase)
        return (s * self.direction[0], s * self.direction[1])


Obstacle = StaticObstacle | SinusoidalObstacle
