"""A single agent and one obstacle crossing its path: prediction + CVaR gets through, the baseline is hit."""

from __future__ import annotations

import math

import torch

from groundstation.experiments.batch_sim import simulate
from groundstation.experiments.collision import CollisionProtocol, planner_config
from groundstation.experiments.collision_scenarios import ObstacleField, Obstacles
from groundstation.patterns import build_pattern

F64 = torch.float64


def _fly(method: str) -> tuple[bool, float, float]:
    """(survived, final x, closest clearance) of an agent flying from (0, 0) to a goal at (14, 0)."""
    cfg = planner_config(method, CollisionProtocol(trials=1, samples=256, seed=0))
    # the obstacle sweeps up the line x = 6 at its peak speed 1 m/s and crosses y = 0 after 4 s,
    # about when the agent gets there: p(t) = (6, y0 + A (sin(w t + phase) - sin(phase)))
    amplitude, omega, crossing = 3.0, 1.0 / 3.0, 4.0
    phase = -omega * crossing
    obstacles = Obstacles(
        centre=torch.tensor([[[6.0, amplitude * math.sin(phase)]]], dtype=F64), radius=torch.tensor([[0.4]], dtype=F64),
        amplitude=torch.tensor([[amplitude]], dtype=F64), omega=torch.tensor([[omega]], dtype=F64),
        phase=torch.tensor([[phase]], dtype=F64), direction=torch.tensor([[[0.0, 1.0]]], dtype=F64),
    )
    world = ObstacleField(obstacles, horizon=cfg.horizon, dt=cfg.dt, predict=method != "baseline", measurement_std=0.05,
                          tracker_acceleration_std=0.6, seed=0)
    goal = build_pattern({"name": "circle", "centre": [14.0, 0.0], "area": 2.0})
    result = simulate(cfg, goal, torch.zeros(1, 1, 2), 110, seed=0, world=world)
    probe = ObstacleField(obstacles, horizon=1, dt=cfg.dt, predict=False, measurement_std=0.05, tracker_acceleration_std=0.6)
    clearance = math.inf
    for t in range(result.positions.shape[0]):
        if bool(result.alive[t, 0, 0]):
            clearance = min(clearance, float(probe.clearance(result.positions[t].to(F64)).min()))
        probe.advance()
    return bool(result.alive[-1, 0, 0]), float(result.positions[-1, 0, 0, 0]), clearance


def test_cvar_agent_clears_a_crossing_obstacle_that_hits_the_baseline() -> None:
    survived, x, clearance = _fly("cvar")
    assert survived and x > 13.0  # reached the goal
    assert clearance > 0.2  # agent radius: never touched
    hit, x_baseline, _ = _fly("baseline")
    assert not hit and x_baseline < 7.0  # removed where the obstacle crosses
