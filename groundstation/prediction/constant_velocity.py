"""The constant-velocity motion model f_o of tracked entities, state [x, y, vx, vy] (paper eq:ukf_obstacle).

The planner never sees an obstacle's true motion law: whatever an obstacle really does, it is
predicted with this model, and the mismatch shows up as growing covariance.
"""

from __future__ import annotations

import torch
from torch import Tensor


def cv_transition(dt: float, *, dtype: torch.dtype, device: torch.device | str | None) -> Tensor:
    """F [4, 4] with x_{t+1} = F x_t for state [x, y, vx, vy] and step dt (s)."""
    f = torch.eye(4, dtype=dtype, device=device)
    f[0, 2] = dt
    f[1, 3] = dt
    return f


def cv_process_noise(dt: float | Tensor, acceleration_std: float, *, dtype: torch.dtype,
                     device: torch.device | str | None) -> Tensor:
    """Q [..., 4, 4]: discrete white-noise acceleration of variance acceleration_std^2 (m^2/s^4) held over dt (s),
    one matrix per element of dt (a float gives [4, 4]).

    Per axis var * [[dt^4/4, dt^3/2], [dt^3/2, dt^2]], laid out for [x, y, vx, vy]; equal to filterpy's
    Q_discrete_white_noise(dim=2, dt, var, block_size=2, order_by_dim=False).
    """
    var = acceleration_std**2
    dt = torch.as_tensor(dt, dtype=dtype, device=device)
    q = torch.zeros(*dt.shape, 4, 4, dtype=dtype, device=device)
    for axis in (0, 1):
        p, v = axis, axis + 2
        q[..., p, p] = var * dt**4 / 4
        q[..., p, v] = q[..., v, p] = var * dt**3 / 2
        q[..., v, v] = var * dt**2
    return q


def cv_step(state: Tensor, dt: float) -> Tensor:
    """f(x): state [..., 4] ([x, y, vx, vy], m and m/s) advanced by dt (s) -> [..., 4]."""
    return torch.cat((state[..., :2] + dt * state[..., 2:], state[..., 2:]), dim=-1)


def position_of(state: Tensor) -> Tensor:
    """h(x): the measured part of state [..., 4] -> [..., 2] (m)."""
    return state[..., :2]
