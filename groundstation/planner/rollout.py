"""Rolling sampled control sequences through the dynamics (Algorithm 1, x_{t+1} = f(x_t, u_t))."""

from __future__ import annotations

from dataclasses import dataclass

import torch
from torch import Tensor

from groundstation.planner.dynamics import Dynamics


@dataclass(frozen=True)
class Rollout:
    """K predicted trajectories per agent.

    states:    [B, N, K, H+1, nx], step 0 the current state.
    positions: [B, N, K, H+1, 2] metres.
    controls:  [B, N, K, H, nu] the (feasible) controls applied at steps 0..H-1.
    dt:        seconds per step.
    """

    states: Tensor
    positions: Tensor
    controls: Tensor
    dt: float

    @property
    def future_positions(self) -> Tensor:
        """Positions at steps 1..H, [B, N, K, H, 2]: where the energies are evaluated."""
        return self.positions[..., 1:, :]

    @property
    def future_velocities(self) -> Tensor:
        """Velocities at steps 1..H, [B, N, K, H, 2] m/s (finite differences of the positions)."""
        return torch.diff(self.positions, dim=-2) / self.dt


def rollout(dynamics: Dynamics, state: Tensor, controls: Tensor, dt: float) -> Rollout:
    """Roll controls [B, N, K, H, nu] out from state [B, N, nx] -> Rollout.

    Controls are first made feasible (dynamics.clamp_control) so that the
    rollout, the weighted average and the applied control all see the same inputs.
    """
    controls = dynamics.clamp_control(controls)
    b, n, k, h = controls.shape[:4]
    x = state.unsqueeze(2).expand(b, n, k, state.shape[-1])
    states = x.new_empty(b, n, k, h + 1, state.shape[-1])
    states[:, :, :, 0] = x
    for t in range(h):
        x = dynamics.advance(x, controls[:, :, :, t], dt)
        states[:, :, :, t + 1] = x
    return Rollout(states=states, positions=dynamics.position(states), controls=controls, dt=dt)
