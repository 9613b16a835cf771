"""One tracked obstacle on filterpy's UnscentedKalmanFilter (the reference the batched UKF is tested against).

The runtime tracker process keeps one `ObstacleTracker` per obstacle it sees on motion capture; the
batch simulator uses the equivalent batched `CvUkf` because it tracks thousands of obstacles per step.
"""

from __future__ import annotations

import copy

import numpy as np
from filterpy.common import Q_discrete_white_noise
from filterpy.kalman import MerweScaledSigmaPoints, UnscentedKalmanFilter

from groundstation.prediction.config import TrackerConfig


def _fx(x: np.ndarray, dt: float) -> np.ndarray:
    return np.array([x[0] + dt * x[2], x[1] + dt * x[3], x[2], x[3]])


def _hx(x: np.ndarray) -> np.ndarray:
    return x[:2]


class ObstacleTracker:
    """Constant-velocity UKF (state [x, y, vx, vy]) of one entity, fed noisy position fixes (paper eq:ukf_obstacle)."""

    def __init__(self, first_fix: np.ndarray, config: TrackerConfig | None = None) -> None:
        """first_fix: [2] position (m) that starts the track with zero velocity and initial_velocity_std."""
        self.config = c = config or TrackerConfig()
        points = MerweScaledSigmaPoints(n=4, alpha=c.sigma_alpha, beta=c.sigma_beta, kappa=c.sigma_kappa)
        self.ukf = UnscentedKalmanFilter(dim_x=4, dim_z=2, dt=c.dt, hx=_hx, fx=_fx, points=points)
        self.ukf.x = np.array([first_fix[0], first_fix[1], 0.0, 0.0], dtype=float)
        self.ukf.P = np.diag([c.measurement_std**2] * 2 + [c.initial_velocity_std**2] * 2)
        self.ukf.R = np.eye(2) * c.measurement_std**2
        self._q_dt: float | None = None

    def _set_q(self, dt: float) -> None:
        if dt != self._q_dt:
            self.ukf.Q = Q_discrete_white_noise(dim=2, dt=dt, var=self.config.acceleration_std**2, block_size=2, order_by_dim=False)
            self._q_dt = dt

    @property
    def state(self) -> tuple[np.ndarray, np.ndarray]:
        """(x [4], P [4, 4]) of the live filter (copies)."""
        return self.ukf.x.copy(), self.ukf.P.copy()

    def step(self, z: np.ndarray | None, dt: float | None = None) -> None:
        """Advance the live filter by dt (s, default config.dt) and fuse fix z [2] (m); None = dropout, predict only."""
        dt = self.config.dt if dt is None else dt
        self._set_q(dt)
        self.ukf.predict(dt=dt)
        if z is not None:
            self.ukf.update(np.asarray(z, dtype=float))

    def predict_horizon(self, steps: int, dt: float | None = None) -> tuple[np.ndarray, np.ndarray]:
        """Mean [steps+1, 2] (m) and covariance [steps+1, 2, 2] (m^2) of future positions; index 0 = now.

        Runs on a deep copy, so the live filter is untouched.
        """
        dt = self.config.dt if dt is None else dt
        shadow = copy.deepcopy(self)
        shadow._set_q(dt)
        means, covs = [shadow.ukf.x[:2].copy()], [shadow.ukf.P[:2, :2].copy()]
        for _ in range(steps):
            shadow.ukf.predict(dt=dt)
            means.append(shadow.ukf.x[:2].copy())
            covs.append(shadow.ukf.P[:2, :2].copy())
        return np.stack(means), np.stack(covs)
