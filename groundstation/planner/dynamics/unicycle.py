"""Fixed-wing aircraft in the plane as a unicycle with stall, speed, acceleration and turn-rate limits.

The paper's fixed-wing generalisation (Generalization to Fixed-Wing UAVs) flies agents that
cannot hover (minimum speed 1.5 m/s), cruise near 9.8 m/s and turn at most 0.5 rad/s. The
limits live here, in the model, so that any control the sampler proposes is feasible: the
controls are clamped to the box C_u, and the speed is clamped to [min_speed, max_speed] as it
is integrated. Nothing else in the planner knows that the agent is a fixed-wing.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import torch
from torch import Tensor

from groundstation.errors import InputError
from groundstation.planner.dynamics.base import Dynamics
from groundstation.planner.typed_mapping import check_settings, positive, setting


@dataclass(frozen=True)
class Unicycle(Dynamics):
    """State x = [p_x, p_y, heading, speed] (m, m, rad, m/s), control u = [acceleration, turn rate] (m/s^2, rad/s).

    Semi-implicit Euler (paper eq:dynamics, x_{t+1} = f(x_t, u_t)), after u is clamped to
    |a| <= max_accel, |omega| <= max_turn_rate:
        v' = clamp(v + a dt, min_speed, max_speed),  theta' = wrap(theta + omega dt),
        p' = p + v' dt (cos theta', sin theta').
    So the ground speed |p' - p| / dt is v' and the course changes by exactly omega dt per step:
    both limits can be checked from logged positions as well as from states.
    """

    min_speed: float = setting(1.5, "stall limit: the speed never drops below this (m/s)", positive)
    max_speed: float = setting(15.0, "the speed never exceeds this (m/s)", positive)
    max_accel: float = setting(3.0, "|dv/dt| <= max_accel along the heading (m/s^2)", positive)
    max_turn_rate: float = setting(0.5, "|d heading/dt| <= max_turn_rate (rad/s)", positive)

    state_dim = 4
    control_dim = 2

    def __post_init__(self) -> None:
        check_settings(self)
        if self.max_speed < self.min_speed:
            raise InputError(f"expected at least min_speed ({self.min_speed:g}), found {self.max_speed:g}", where="dynamics.max_speed")

    @property
    def control_scale(self) -> tuple[float, ...]:
        return (self.max_accel, self.max_turn_rate)

    def advance(self, state: Tensor, control: Tensor, dt: float) -> Tensor:
        p, heading, speed = state[..., :2], state[..., 2], state[..., 3]
        speed_next = (speed + control[..., 0] * dt).clamp(self.min_speed, self.max_speed)
        heading_next = _wrap(heading + control[..., 1] * dt)
        step = (speed_next * dt).unsqueeze(-1) * torch.stack((torch.cos(heading_next), torch.sin(heading_next)), dim=-1)
        return torch.cat((p + step, heading_next.unsqueeze(-1), speed_next.unsqueeze(-1)), dim=-1)

    def clamp_control(self, control: Tensor) -> Tensor:
        accel = control[..., 0].clamp(-self.max_accel, self.max_accel)
        turn = control[..., 1].clamp(-self.max_turn_rate, self.max_turn_rate)
        return torch.stack((accel, turn), dim=-1)

    def position(self, state: Tensor) -> Tensor:
        return state[..., :2]

    def velocity(self, state: Tensor) -> Tensor:
        heading, speed = state[..., 2], state[..., 3]
        return speed.unsqueeze(-1) * torch.stack((torch.cos(heading), torch.sin(heading)), dim=-1)

    def state_from(self, position: Tensor, velocity: Tensor) -> Tensor:
        """Heading along `velocity` [..., 2] (along +x where it is zero), speed |velocity| clamped into the limits."""
        velocity = velocity.to(position)
        heading = torch.atan2(velocity[..., 1], velocity[..., 0])
        speed = torch.hypot(velocity[..., 0], velocity[..., 1]).clamp(self.min_speed, self.max_speed)
        return torch.cat((position, heading.unsqueeze(-1), speed.unsqueeze(-1)), dim=-1)


def _wrap(angle: Tensor) -> Tensor:
    """Angle [...] (rad) wrapped into [-pi, pi)."""
    return torch.remainder(angle + math.pi, 2 * math.pi) - math.pi
