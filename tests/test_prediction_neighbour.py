"""Neighbour roll-forward (paper eq:ukf_neighbor): one UKF step per cycle of message age."""

from __future__ import annotations

import torch

from groundstation.prediction import NeighbourPredictionConfig, roll_forward_shared_trajectory

DT = 0.1


def _straight_plan() -> torch.Tensor:
    t = torch.arange(16, dtype=torch.float64) * DT
    return torch.stack((1.0 + 1.2 * t, -0.5 + 0.4 * t), dim=-1)  # [16, 2], 1.26 m/s


def test_one_cycle_slides_a_constant_velocity_plan_by_one_step() -> None:
    plan = _straight_plan()
    mean, _ = roll_forward_shared_trajectory(plan, None, horizon_dt=DT, age=1)
    torch.testing.assert_close(mean[:-1], plan[1:], atol=1e-9, rtol=0)
    torch.testing.assert_close(mean[-1], 2 * plan[-1] - plan[-2], atol=1e-9, rtol=0)


def test_uncertainty_grows_with_message_age_and_along_the_horizon() -> None:
    plan = _straight_plan().expand(4, 16, 2)
    shared = torch.eye(2, dtype=torch.float64).expand(4, 16, 2, 2) * 0.01
    _, cov = roll_forward_shared_trajectory(plan, shared, horizon_dt=DT, age=torch.tensor([0, 1, 2, 5]))
    torch.testing.assert_close(cov[0], shared[0])  # a fresh message is taken as sent
    trace = cov.diagonal(dim1=-2, dim2=-1).sum(-1)  # [4 ages, 16 steps]
    assert torch.all(trace[1:] > trace[:-1])
    _, built = roll_forward_shared_trajectory(plan[0], None, horizon_dt=DT, age=0, config=NeighbourPredictionConfig(position_std=0.05))
    torch.testing.assert_close(built[0], torch.eye(2, dtype=torch.float64) * 0.05**2)
    assert torch.all(torch.diff(built.diagonal(dim1=-2, dim2=-1).sum(-1)) > 0)
