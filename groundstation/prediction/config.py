"""Settings of the UKF prediction of obstacles and neighbours (paper eq:ukf_obstacle, eq:ukf_neighbor).

All values are SI: seconds, metres, metres per second, metres per second squared.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass, fields
from typing import Any

from groundstation.errors import InputError


def _positive(value: Any, where: str, *, allow_zero: bool = False) -> float:
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        raise InputError(f"expected a number, found {value!r}", where=where)
    v = float(value)
    if not math.isfinite(v) or v < 0 or (v == 0 and not allow_zero):
        raise InputError(f"expected a {'non-negative' if allow_zero else 'positive'} number, found {value!r}", where=where)
    return v


@dataclass(frozen=True)
class TrackerConfig:
    """Constant-velocity UKF of one tracked entity, state [x, y, vx, vy].

    dt: prediction step (s), also the horizon step of the planner.
    acceleration_std: sigma_a of the white-noise acceleration that drives the model (m/s^2); the process
        noise is the discrete white-noise block var * [[dt^4/4, dt^3/2], [dt^3/2, dt^2]] per axis.
    measurement_std: standard deviation of a position measurement per axis (m); R = measurement_std^2 I.
    initial_velocity_std: velocity uncertainty when a track starts from a single position fix (m/s).
    sigma_alpha, sigma_beta, sigma_kappa: Merwe scaled sigma points (paper "Unscented Transform").
    """

    dt: float = 0.1
    acceleration_std: float = 1.0
    measurement_std: float = 0.05
    initial_velocity_std: float = 1.0
    sigma_alpha: float = 0.1
    sigma_beta: float = 2.0
    sigma_kappa: float = -1.0

    def __post_init__(self) -> None:
        _positive(self.dt, "dt")
        _positive(self.acceleration_std, "acceleration_std", allow_zero=True)
        _positive(self.measurement_std, "measurement_std")
        _positive(self.initial_velocity_std, "initial_velocity_std")
        _check_sigma_points(self.sigma_alpha, self.sigma_beta, self.sigma_kappa)

    @classmethod
    def from_mapping(cls, m: Mapping[str, Any] | None, *, where: str = "prediction.tracker") -> TrackerConfig:
        """Typed settings from a mission/config mapping; unknown or bad fields raise InputError naming them."""
        return _from_mapping(cls, m, where)


@dataclass(frozen=True)
class NeighbourPredictionConfig:
    """Roll-forward of a neighbour's shared trajectory (paper eq:ukf_neighbor).

    acceleration_std: white-noise acceleration of the neighbour model f_j (m/s^2): how far a neighbour may
        deviate from its own plan per cycle.
    position_std: standard deviation of a shared position when the message carries no covariance (m).
    velocity_std: uncertainty of the velocity implied by the shared plan (m/s).
    """

    acceleration_std: float = 1.0
    position_std: float = 0.02
    velocity_std: float = 0.1
    sigma_alpha: float = 0.1
    sigma_beta: float = 2.0
    sigma_kappa: float = -1.0

    def __post_init__(self) -> None:
        _positive(self.acceleration_std, "acceleration_std", allow_zero=True)
        _positive(self.position_std, "position_std")
        _positive(self.velocity_std, "velocity_std")
        _check_sigma_points(self.sigma_alpha, self.sigma_beta, self.sigma_kappa)

    @classmethod
    def from_mapping(cls, m: Mapping[str, Any] | None, *, where: str = "prediction.neighbours") -> NeighbourPredictionConfig:
        """Typed settings from a mapping; unknown or bad fields raise InputError naming them."""
        return _from_mapping(cls, m, where)


def _check_sigma_points(alpha: float, beta: float, kappa: float, n: int = 4) -> None:
    """Merwe's sigma points of an n-dimensional state (x, y, vx, vy): 0 < alpha <= 1, beta finite, n + kappa > 0
    (else the weights are NaN or n + lambda negative, and the Cholesky factor of the sigma points fails)."""
    _positive(alpha, "sigma_alpha")
    if alpha > 1:
        raise InputError(f"expected a number in (0, 1], found {alpha}", where="sigma_alpha")
    if not math.isfinite(beta):
        raise InputError(f"expected a finite number, found {beta}", where="sigma_beta")
    if not (math.isfinite(kappa) and n + kappa > 0):
        raise InputError(f"expected n + kappa > 0 (n = {n}), found kappa = {kappa}", where="sigma_kappa")


def _from_mapping(cls, m, where):
    if m is None:
        return cls()
    if not isinstance(m, Mapping):
        raise InputError(f"expected a mapping, found {type(m).__name__}", where=where)
    names = {f.name for f in fields(cls)}
    for key in m:
        if key not in names:
            raise InputError(f"unknown field (expected one of {', '.join(sorted(names))})", where=f"{where}.{key}")
    for key, value in m.items():
        if isinstance(value, bool) or not isinstance(value, (int, float)):
            raise InputError(f"expected a number, found {value!r}", where=f"{where}.{key}")
    try:
        return cls(**{k: float(v) for k, v in m.items()})
    except InputError as exc:
        raise InputError(str(exc).split(": ", 1)[-1], where=f"{where}.{exc.where}") from None
