"""One drone's state from motion capture: a constant-velocity Kalman filter (filterpy) and loss detection.

State [x, y, z, vx, vy, vz] (m, m/s), measurement the mocap position [x, y, z]
(m). The model is a white-noise acceleration of std `acceleration_std` (m/s^2)
held over each frame interval, the process noise filterpy's
Q_discrete_white_noise builds; R = measurement_std^2 I. Before its first pose
the estimate is the mission's initial position with `initial_position_std`.

Loss (Crazyswarm2's "tracking lost" safety, crazyswarm2 #38): a drone with no
pose for `loss_timeout_s` of mocap time is lost; the estimate is then predicted
on (the covariance grows) until a pose comes back. Time counts from the first
frame the estimator saw, so a drone that motion capture never sees is lost too.
"""

from __future__ import annotations

import functools
import math
from dataclasses import dataclass

import numpy as np
from filterpy.common import Q_discrete_white_noise
from filterpy.kalman import KalmanFilter

from groundstation.errors import InputError

_EPS_S = 1e-9  # frame times are k / rate: compare them with a tolerance below any frame interval


@functools.lru_cache(maxsize=64)
def _model(dt: float, variance: float) -> tuple[np.ndarray, np.ndarray]:
    """(F, Q) of the constant-velocity model over dt s, built once per interval: a tracker's filters all step
    over the same few intervals (one frame, or several where frames were left out), and building Q costs as
    much as the filter's predict. Read-only: filterpy reads F and Q and never writes them."""
    f = np.eye(6)
    f[:3, 3:] = np.eye(3) * dt
    q = Q_discrete_white_noise(dim=2, dt=dt, var=variance, block_size=3, order_by_dim=False)
    f.flags.writeable = q.flags.writeable = False
    return f, q


@dataclass(frozen=True)
class EstimatorConfig:
    """acceleration_std m/s^2, measurement_std m, initial_*_std m and m/s, loss_timeout_s s of mocap time;
    max_coast_s: how long past its last fix a drone's estimate is predicted on, then held (its covariance grows
    with the cube of the time: 900 s of occlusion took it past what a DroneState may carry)."""

    acceleration_std: float = 3.0
    measurement_std: float = 0.001
    initial_position_std: float = 0.5
    initial_velocity_std: float = 1.0
    loss_timeout_s: float = 0.25
    max_coast_s: float = 10.0

    def __post_init__(self) -> None:
        for name in ("acceleration_std", "measurement_std", "initial_position_std", "initial_velocity_std",
                     "loss_timeout_s", "max_coast_s"):
            value = getattr(self, name)
            if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value) or value <= 0:
                raise InputError(f"expected a positive number, found {value!r}", where=f"tracker.{name}")


class DroneEstimator:
    """Kalman filter of one drone; `step(t, z)` once per mocap frame, z = position [3] m or None (not seen)."""

    def __init__(self, name: str, initial_position: tuple[float, float, float] | np.ndarray,
                 config: EstimatorConfig | None = None) -> None:
        self.name = name
        self.config = c = config or EstimatorConfig()
        self.kf = KalmanFilter(dim_x=6, dim_z=3)
        self.kf.x = np.concatenate([np.asarray(initial_position, dtype=float), np.zeros(3)])
        self.kf.P = np.diag([c.initial_position_std**2] * 3 + [c.initial_velocity_std**2] * 3)
        self.kf.H = np.hstack([np.eye(3), np.zeros((3, 3))])
        self.kf.R = np.eye(3) * c.measurement_std**2
        self.time: float | None = None  # time of the estimate, s
        self.last_fix_time: float | None = None
        self.fixes = 0

    def step(self, t: float, z: np.ndarray | tuple[float, float, float] | None) -> None:
        """Predict the estimate to time t (s) and fuse position z [3] (m) if given. Older t: ignored."""
        if self.time is None:
            self.time = self.last_fix_time = t  # the loss timeout counts from the first frame seen
        elif t > self.time + _EPS_S:
            assert self.last_fix_time is not None  # set with time, at the first frame
            until = min(t, self.last_fix_time + self.config.max_coast_s)
            if until > self.time + _EPS_S:
                # rounded to the ns: intervals of k / rate computed from different frames differ in the last bits
                self.kf.F, self.kf.Q = _model(round(until - self.time, 9), self.config.acceleration_std**2)
                self.kf.predict()
            self.time = t
        elif t < self.time - _EPS_S:
            return  # a frame from the past (reordered): the filter has moved on
        if z is not None:
            self.kf.update(np.asarray(z, dtype=float))
            self.last_fix_time = t
            self.fixes += 1

    def lost_at(self, t: float) -> bool:
        """No pose for loss_timeout_s of mocap time at time t (s)."""
        if self.last_fix_time is None:
            return False
        return t - self.last_fix_time >= self.config.loss_timeout_s - _EPS_S

    @property
    def lost(self) -> bool:
        return self.time is not None and self.lost_at(self.time)

    @property
    def position(self) -> np.ndarray:
        """[3] m (a copy)."""
        return np.array(self.kf.x[:3], dtype=float)

    @property
    def velocity(self) -> np.ndarray:
        """[3] m/s (a copy)."""
        return np.array(self.kf.x[3:], dtype=float)

    @property
    def covariance(self) -> np.ndarray:
        """[6, 6] of (x, y, z, vx, vy, vz), symmetrised (a copy)."""
        p = np.asarray(self.kf.P, dtype=float)
        return 0.5 * (p + p.T)
