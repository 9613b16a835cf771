"""Roll-forward of a neighbour's shared trajectory (paper eq:ukf_neighbor, Algorithm 1 lines 5-8).

A neighbour publishes the trajectory it planned last cycle. By the time it is used, that plan is
`age` cycles old, so each of its points is advanced by one UKF prediction step per cycle with the
neighbour model f_j (constant velocity along its own plan): the mean slides along the plan and the
covariance grows with the message's age. A plan sent without covariance gets one that starts at
position_std and grows along the horizon by the same UKF recursion.
"""

from __future__ import annotations

import torch
from torch import Tensor

from groundstation.prediction.config import NeighbourPredictionConfig
from groundstation.prediction.constant_velocity import cv_process_noise, cv_step
from groundstation.prediction.sigma_points import MerweWeights, ukf_predict


def _plan_velocity(mean: Tensor, horizon_dt: float) -> Tensor:
    """Velocity [..., H+1, 2] implied by consecutive plan points; the last point keeps the last velocity."""
    v = (mean[..., 1:, :] - mean[..., :-1, :]) / horizon_dt
    return torch.cat((v, v[..., -1:, :]), dim=-2)


def roll_forward_shared_trajectory(
    mean: Tensor,
    cov: Tensor | None,
    *,
    horizon_dt: float,
    cycle_dt: float | None = None,
    age: int | Tensor = 1,
    config: NeighbourPredictionConfig | None = None,
) -> tuple[Tensor, Tensor]:
    """The shared plan as seen now: (mean [..., H+1, 2] m, cov [..., H+1, 2, 2] m^2).

    mean: [..., H+1, 2] positions of the received plan, one every horizon_dt seconds.
    cov: [..., H+1, 2, 2] shared position covariance, or None (then built along the horizon).
    age: planning cycles since the plan was made (int or a tensor [...] per neighbour); each cycle is
        one UKF prediction by cycle_dt (default horizon_dt).
    """
    c = config or NeighbourPredictionConfig()
    cycle_dt = horizon_dt if cycle_dt is None else cycle_dt
    weights = MerweWeights(4, c.sigma_alpha, c.sigma_beta, c.sigma_kappa)
    dd = dict(dtype=mean.dtype, device=mean.device)
    state = torch.cat((mean, _plan_velocity(mean, horizon_dt)), dim=-1)
    p = torch.zeros(*state.shape, 4, **dd)
    p[..., 2:, 2:] = torch.eye(2, **dd) * c.velocity_std**2
    if cov is None:
        p0 = p[..., 0, :, :].clone()
        p0[..., :2, :2] = torch.eye(2, **dd) * c.position_std**2
        q_h = cv_process_noise(horizon_dt, c.acceleration_std, **dd)
        # the sender's uncertainty grows along its own horizon: Sigma_{t+1} = UKF_predict(Sigma_t)
        rows = [p0]
        for t in range(mean.shape[-2] - 1):
            _, nxt = ukf_predict(state[..., t, :], rows[-1], lambda s: cv_step(s, horizon_dt), weights, q_h)
            rows.append(nxt)
        p = torch.stack(rows, dim=-3)
    else:
        p[..., :2, :2] = cov
    q = cv_process_noise(cycle_dt, c.acceleration_std, **dd)
    age_t = torch.as_tensor(age, device=mean.device)
    for k in range(int(age_t.max().item()) if age_t.numel() else 0):
        # one cycle of message age: one prediction step (eq:ukf_neighbor), only where the message is that old
        x_new, p_new = ukf_predict(state, p, lambda s: cv_step(s, cycle_dt), weights, q)
        active = (age_t > k).reshape(age_t.shape + (1, 1))
        state = torch.where(active, x_new, state)
        p = torch.where(active.unsqueeze(-1), p_new, p)
    return state[..., :2], p[..., :2, :2]
