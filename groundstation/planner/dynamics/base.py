"""The dynamics interface the planner rolls out (paper eq:dynamics, x_{t+1} = f(x_t, u_t)).

The planner never looks inside a state or a control: it asks the model for
positions (the energies live in the plane), for feasible controls and for the
scale of each control channel. A quadrotor (double integrator: u = acceleration)
and a fixed-wing (unicycle: u = [acceleration, turn rate]) are both models.
"""

from __future__ import annotations

from abc import ABC, abstractmethod

from torch import Tensor


class Dynamics(ABC):
    """A batched discrete-time motion model; every method takes any leading dims."""

    state_dim: int
    control_dim: int

    @property
    @abstractmethod
    def control_scale(self) -> tuple[float, ...]:
        """Magnitude of a full control on each channel (control units); normalises the effort term."""

    def step(self, state: Tensor, control: Tensor, dt: float) -> Tensor:
        """x_{t+1} = f(x_t, u_t): state [..., nx], any control [..., nu] (made feasible first), dt seconds -> [..., nx]."""
        return self.advance(state, self.clamp_control(control), dt)

    @abstractmethod
    def advance(self, state: Tensor, control: Tensor, dt: float) -> Tensor:
        """x_{t+1} = f(x_t, u_t) for a control already feasible (rollouts clamp all steps at once)."""

    def rollout_states(self, state: Tensor, controls: Tensor, dt: float) -> Tensor:
        """States at steps 1..H for feasible controls: state [B, N, nx], controls [B, N, H, K, nu] -> [B, N, H, K, nx].

        A model may override this with a faster batched form; the result must equal repeated `advance`.
        """
        b, n, h, k = controls.shape[:4]
        x = state.unsqueeze(2).expand(b, n, k, state.shape[-1])
        states = x.new_empty(b, n, h, k, state.shape[-1])
        for t in range(h):
            x = self.advance(x, controls[:, :, t], dt)
            states[:, :, t] = x
        return states

    @abstractmethod
    def clamp_control(self, control: Tensor) -> Tensor:
        """The feasible control nearest to `control` [..., nu] -> [..., nu] (input constraint set C_u)."""

    @abstractmethod
    def position(self, state: Tensor) -> Tensor:
        """Planar position in metres: [..., nx] -> [..., 2]."""

    @abstractmethod
    def velocity(self, state: Tensor) -> Tensor:
        """Planar velocity in m/s: [..., nx] -> [..., 2]."""

    @abstractmethod
    def state_from(self, position: Tensor, velocity: Tensor) -> Tensor:
        """A state at `position` [..., 2] moving with `velocity` [..., 2] -> [..., nx]."""
