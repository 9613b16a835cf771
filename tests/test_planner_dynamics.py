"""The double integrator: step, limits and the interface the planner uses."""

import torch

from groundstation.planner import DYNAMICS_MODELS, DoubleIntegrator, build_dynamics, rollout


def test_step_integrates_acceleration_and_velocity():
    dyn = DoubleIntegrator(max_speed=10.0, max_accel=10.0)
    x = dyn.state_from(torch.tensor([1.0, 2.0]), torch.tensor([0.5, 0.0]))
    nxt = dyn.step(x, torch.tensor([1.0, -2.0]), 0.1)
    v = torch.tensor([0.6, -0.2])
    torch.testing.assert_close(dyn.velocity(nxt), v)
    torch.testing.assert_close(dyn.position(nxt), torch.tensor([1.0, 2.0]) + 0.5 * (torch.tensor([0.5, 0.0]) + v) * 0.1)


def test_acceleration_and_speed_are_clamped_in_norm():
    dyn = DoubleIntegrator(max_speed=1.0, max_accel=2.0)
    torch.testing.assert_close(dyn.clamp_control(torch.tensor([[3.0, 4.0], [0.3, 0.4]])), torch.tensor([[1.2, 1.6], [0.3, 0.4]]))
    x = dyn.state_from(torch.zeros(2), torch.tensor([0.9, 0.0]))
    for _ in range(20):
        x = dyn.step(x, torch.tensor([5.0, 0.0]), 0.1)
    torch.testing.assert_close(torch.linalg.vector_norm(dyn.velocity(x)), torch.tensor(1.0))


def test_batched_rollout_shapes_and_agreement_with_step():
    dyn = DoubleIntegrator()
    state = torch.randn(2, 3, 4)
    controls = torch.randn(2, 3, 5, 7, 2)  # [B, N, H, K, nu]
    r = rollout(dyn, state, controls, 0.1)
    assert r.states.shape == (2, 3, 5, 7, 4) and r.step_positions.shape == (2, 3, 5, 7, 2)
    assert r.future_positions.shape == (2, 3, 7, 5, 2)
    x = state[1, 2]
    for t in range(5):
        x = dyn.step(x, controls[1, 2, t, 4], 0.1)
    torch.testing.assert_close(r.states[1, 2, -1, 4], x)


def test_models_are_chosen_by_name():
    assert DYNAMICS_MODELS["double_integrator"] is DoubleIntegrator
    assert build_dynamics({"model": "double_integrator", "max_accel": 1.0}) == DoubleIntegrator(max_accel=1.0)
