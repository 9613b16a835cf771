"""UKF prediction of tracked entities (paper eq:ukf_obstacle): filterpy reference, batched torch, horizon."""

from __future__ import annotations

import numpy as np
import pytest
import torch

from groundstation.errors import InputError
from groundstation.prediction import CvUkf, TrackerConfig, TrackState
from groundstation.prediction.obstacle_tracker import ObstacleTracker

CFG = TrackerConfig(dt=0.1, acceleration_std=0.8, measurement_std=0.05, initial_velocity_std=1.0)


def _noisy_track(rng: np.random.Generator, steps: int) -> np.ndarray:
    """Fixes of a target on a curve (not constant velocity), [steps, 2] metres."""
    t = np.arange(steps) * CFG.dt
    truth = np.stack((1.0 * t, 0.8 * np.sin(1.5 * t)), axis=-1)
    return truth + rng.normal(0.0, CFG.measurement_std, truth.shape)


def test_horizon_of_a_constant_velocity_target_is_the_analytic_mean_and_kf_covariance() -> None:
    x0 = np.array([1.0, -2.0, 0.8, 0.3])
    p0 = np.diag([0.01, 0.02, 0.05, 0.04])
    p0[0, 2] = p0[2, 0] = 0.01
    tracker = ObstacleTracker(x0[:2], CFG)
    tracker.ukf.x, tracker.ukf.P = x0.copy(), p0.copy()
    mean, cov = tracker.predict_horizon(15)

    f = np.eye(4)
    f[0, 2] = f[1, 3] = CFG.dt
    dt, var = CFG.dt, CFG.acceleration_std**2
    q = np.zeros((4, 4))
    for a in (0, 1):
        q[a, a], q[a, a + 2], q[a + 2, a], q[a + 2, a + 2] = var * dt**4 / 4, var * dt**3 / 2, var * dt**3 / 2, var * dt**2
    p = p0.copy()
    for t in range(16):
        np.testing.assert_allclose(mean[t], x0[:2] + t * dt * x0[2:], atol=1e-12)
        np.testing.assert_allclose(cov[t], p[:2, :2], atol=1e-12)
        p = f @ p @ f.T + q
    traces = np.trace(cov, axis1=1, axis2=2)
    assert np.all(np.diff(traces) > 0)


def test_horizon_prediction_leaves_the_live_filter_alone() -> None:
    fixes = _noisy_track(np.random.default_rng(1), 20)
    a, b = ObstacleTracker(fixes[0], CFG), ObstacleTracker(fixes[0], CFG)
    for z in fixes[1:10]:
        a.step(z)
        b.step(z)
    a.predict_horizon(15)
    for z in fixes[10:]:
        a.step(z)
        b.step(z)
    np.testing.assert_array_equal(a.state[0], b.state[0])
    np.testing.assert_array_equal(a.state[1], b.state[1])


def test_batched_torch_ukf_equals_filterpy_per_track() -> None:
    rng = np.random.default_rng(0)
    tracks = [_noisy_track(rng, 40) + rng.normal(0, 3, 2) for _ in range(5)]
    dropped = rng.random((5, 40)) < 0.15  # mocap dropouts: predict only
    refs = [ObstacleTracker(tr[0], CFG) for tr in tracks]
    ukf = CvUkf(CFG)
    z = torch.tensor(np.stack(tracks), dtype=torch.float64)  # [5, 40, 2]
    state = ukf.start(z[:, 0])
    for k in range(1, 40):
        for i, ref in enumerate(refs):
            ref.step(None if dropped[i, k] else tracks[i][k])
        state = ukf.step(state, z[:, k], valid=torch.from_numpy(~dropped[:, k]))
    for i, ref in enumerate(refs):
        x, p = ref.state
        np.testing.assert_allclose(state.x[i].numpy(), x, atol=1e-6)
        np.testing.assert_allclose(state.P[i].numpy(), p, atol=1e-6)
        m_ref, c_ref = ref.predict_horizon(15)
        m, c = ukf.predict_horizon(TrackState(state.x[i], state.P[i]), 15)
        np.testing.assert_allclose(m.numpy(), m_ref, atol=1e-6)
        np.testing.assert_allclose(c.numpy(), c_ref, atol=1e-6)


def test_tracker_learns_the_velocity_from_positions_only() -> None:
    rng = np.random.default_rng(3)
    t = np.arange(60) * CFG.dt
    fixes = np.stack((0.9 * t, -0.4 * t), axis=-1) + rng.normal(0, CFG.measurement_std, (60, 2))
    ukf = CvUkf(CFG)
    z = torch.tensor(fixes)
    state = ukf.start(z[0])
    for k in range(1, 60):
        state = ukf.step(state, z[k])
    np.testing.assert_allclose(state.x[2:].numpy(), [0.9, -0.4], atol=0.15)


def test_bad_tracker_settings_name_the_field() -> None:
    with pytest.raises(InputError, match=r"prediction\.tracker\.measurement_std"):
        TrackerConfig.from_mapping({"measurement_std": -0.1})
    with pytest.raises(InputError, match=r"prediction\.tracker\.speed"):
        TrackerConfig.from_mapping({"speed": 1.0})
