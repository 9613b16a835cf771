"""Quadrotor in the plane as a double integrator with acceleration and speed limits."""

from __future__ import annotations

from dataclasses import dataclass

import torch
from torch import Tensor

from groundstation.planner.dynamics.base import Dynamics
from groundstation.planner.typed_mapping import check_settings, positive, setting


def _clamp_norm(v: Tensor, limit: float) -> Tensor:
    """v [..., 2] scaled down where its norm exceeds `limit` -> [..., 2]."""
    norm = torch.hypot(v[..., 0], v[..., 1]).unsqueeze(-1)
    return v * (limit / norm.clamp_min(limit))


@dataclass(frozen=True)
class DoubleIntegrator(Dynamics):
    """State x = [p_x, p_y, v_x, v_y] (m, m/s), control u = [a_x, a_y] (m/s^2).

    v' = clamp(v + clamp(u) dt, max_speed); p' = p + (v + v') dt / 2, with both
    clamps on the Euclidean norm (a quadrotor's tilt bounds |a|, its controller |v|).
    """

    max_speed: float = setting(1.5, "speed limit |v| <= max_speed (m/s)", positive)
    max_accel: float = setting(3.0, "acceleration limit |a| <= max_accel (m/s^2)", positive)

    state_dim = 4
    control_dim = 2

    def __post_init__(self) -> None:
        check_settings(self)

    @property
    def control_scale(self) -> tuple[float, ...]:
        return (self.max_accel, self.max_accel)

    def advance(self, state: Tensor, control: Tensor, dt: float) -> Tensor:
        p, v = state[..., :2], state[..., 2:]
        v_next = _clamp_norm(v + control * dt, self.max_speed)
        return torch.cat((p + (v + v_next) * (0.5 * dt), v_next), dim=-1)

    def rollout_states(self, state: Tensor, controls: Tensor, dt: float) -> Tensor:
        """`advance` repeated, written straight into one [B, N, H, K, 4] tensor (no per-step concatenation)."""
        b, n, h, k = controls.shape[:4]
        states = controls.new_empty(b, n, h, k, 4)
        positions, velocities = states[..., :2], states[..., 2:]
        p = state[..., None, :2].expand(b, n, k, 2)
        v = state[..., None, 2:].expand(b, n, k, 2)
        for t in range(h):
            v_next = torch.add(v, controls[:, :, t], alpha=dt, out=velocities[:, :, t])
            speed = torch.hypot(v_next[..., 0], v_next[..., 1]).unsqueeze(-1)
            v_next.mul_(speed.clamp_min_(self.max_speed).reciprocal_().mul_(self.max_speed))
            p = torch.add(p, v.add(v_next), alpha=0.5 * dt, out=positions[:, :, t])
            v = v_next
        return states

    def clamp_control(self, control: Tensor) -> Tensor:
        return _clamp_norm(control, self.max_accel)

    def position(self, state: Tensor) -> Tensor:
        return state[..., :2]

    def velocity(self, state: Tensor) -> Tensor:
        return state[..., 2:]

    def state_from(self, position: Tensor, velocity: Tensor) -> Tensor:
        return torch.cat((position, velocity.to(position)), dim=-1)
