"""Rolling sampled control sequences through the dynamics (Algorithm 1, x_{t+1} = f(x_t, u_t)).

Rollouts are stored time-major, [B, N, H, K, ...]: the K samples of one step are contiguous, so a
pairwise term handles one step as one block without copies. `future_positions` is the same
memory seen sample-major, [B, N, K, H, 2], the layout of the energies' results [B, N, K, H].
"""

from __future__ import annotations

from dataclasses import dataclass

from torch import Tensor

from groundstation.planner.dynamics import Dynamics


@dataclass(frozen=True)
class Rollout:
    """K predicted trajectories per agent.

    start:          [B, N, nx] the current state (step 0, the same for every sample).
    start_position: [B, N, 2] metres, its position.
    states:         [B, N, H, K, nx] the states at steps 1..H.
    step_positions: [B, N, H, K, 2] metres at steps 1..H: where the energies are evaluated.
    controls:       [B, N, H, K, nu] the (feasible) controls applied at steps 0..H-1.
    dt:             seconds per step.
    """

    start: Tensor
    start_position: Tensor
    states: Tensor
    step_positions: Tensor
    controls: Tensor
    dt: float

    @property
    def future_positions(self) -> Tensor:
        """Positions at steps 1..H sample-major, [B, N, K, H, 2] metres (a view of step_positions)."""
        return self.step_positions.transpose(2, 3)


def rollout(dynamics: Dynamics, state: Tensor, controls: Tensor, dt: float) -> Rollout:
    """Roll controls [B, N, H, K, nu] out from state [B, N, nx] -> Rollout.

    Controls are first made feasible (dynamics.clamp_control) so that the rollout,
    the weighted average and the applied control all see the same inputs.
    """
    controls = dynamics.clamp_control(controls)
    states = dynamics.rollout_states(state, controls, dt)
    positions = dynamics.position(states).contiguous()
    return Rollout(
        start=state, start_position=dynamics.position(state), states=states, step_positions=positions, controls=controls, dt=dt
    )
