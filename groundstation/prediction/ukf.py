"""Batched constant-velocity UKF for many tracked entities at once (torch, CPU or CUDA).

One `TrackState` holds any number of tracks (leading dims, e.g. [trials, obstacles]); every call is
pure: it returns a new state and never changes its input, so a horizon prediction cannot disturb
the live filter. It computes what filterpy's UnscentedKalmanFilter computes per track (tested to 1e-6)
without a Python loop over tracks, which the batch simulator needs.
"""

from __future__ import annotations

from typing import NamedTuple

import torch
from torch import Tensor

from groundstation.prediction.config import TrackerConfig
from groundstation.prediction.constant_velocity import cv_process_noise, cv_step, position_of
from groundstation.prediction.sigma_points import MerweWeights, sigma_points, ukf_predict, unscented_transform


class TrackState(NamedTuple):
    """x [..., 4] ([x, y, vx, vy] in m, m/s) and its covariance P [..., 4, 4]."""

    x: Tensor
    P: Tensor


class CvUkf:
    """UKF with the constant-velocity model and position measurements (paper eq:ukf_obstacle)."""

    def __init__(self, config: TrackerConfig | None = None) -> None:
        self.config = config or TrackerConfig()
        c = self.config
        self.weights = MerweWeights(4, c.sigma_alpha, c.sigma_beta, c.sigma_kappa)

    def start(self, z: Tensor) -> TrackState:
        """Tracks started from first position fixes z [..., 2] (m): velocity unknown (zero, initial_velocity_std)."""
        c = self.config
        x = torch.cat((z, torch.zeros_like(z)), dim=-1)
        var = torch.tensor([c.measurement_std**2] * 2 + [c.initial_velocity_std**2] * 2, dtype=z.dtype, device=z.device)
        return TrackState(x, torch.diag_embed(var.expand(x.shape)).clone())

    def predict(self, state: TrackState, dt: float | None = None) -> TrackState:
        """The state dt seconds later (default config.dt) under the constant-velocity model."""
        dt = self.config.dt if dt is None else dt
        q = cv_process_noise(dt, self.config.acceleration_std, dtype=state.x.dtype, device=state.x.device)
        return TrackState(*ukf_predict(state.x, state.P, lambda s: cv_step(s, dt), self.weights, q))

    def update(self, state: TrackState, z: Tensor, valid: Tensor | None = None) -> TrackState:
        """Fuse position measurements z [..., 2] (m); tracks where valid [...] is False keep their prior."""
        wm, wc = self.weights.wm_wc(dtype=state.x.dtype, device=state.x.device)
        chi = sigma_points(state.x, state.P, self.weights)
        chi_z = position_of(chi)
        r = torch.eye(2, dtype=z.dtype, device=z.device) * self.config.measurement_std**2
        zp, s = unscented_transform(chi_z, wm, wc, r)
        pxz = torch.einsum("s,...sa,...sb->...ab", wc, chi - state.x.unsqueeze(-2), chi_z - zp.unsqueeze(-2))
        gain = torch.linalg.solve(s, pxz.mT).mT  # K = Pxz S^-1, S symmetric
        x = state.x + (gain @ (z - zp).unsqueeze(-1)).squeeze(-1)
        p = state.P - gain @ s @ gain.mT
        if valid is not None:
            x = torch.where(valid.unsqueeze(-1), x, state.x)
            p = torch.where(valid[..., None, None], p, state.P)
        return TrackState(x, p)

    def step(self, state: TrackState, z: Tensor, valid: Tensor | None = None, dt: float | None = None) -> TrackState:
        """One tracking cycle: predict by dt, then fuse z [..., 2] where valid."""
        return self.update(self.predict(state, dt), z, valid)

    def predict_horizon(self, state: TrackState, steps: int, dt: float | None = None) -> tuple[Tensor, Tensor]:
        """Predicted positions over the planning horizon (paper eq:ukf_obstacle, Algorithm 1 lines 9-13).

        Returns mean [..., steps+1, 2] (m) and covariance [..., steps+1, 2, 2] (m^2); index 0 is the
        current estimate. `state` is not changed.
        """
        means, covs = [state.x[..., :2]], [state.P[..., :2, :2]]
        for _ in range(steps):
            state = self.predict(state, dt)
            means.append(state.x[..., :2])
            covs.append(state.P[..., :2, :2])
        return torch.stack(means, dim=-2), torch.stack(covs, dim=-3)
