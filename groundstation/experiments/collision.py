"""Experiment 3: uncertainty-aware collision avoidance (paper Table "Comprehensive Performance").

Each (scenario, method) cell runs all its trials as one batch of the batch simulator: the swarm
travels through an ObstacleField (experiments.collision_scenarios) to the goal region, which the
boundary potential pulls it towards. Methods differ only in the collision potential and in what
it is fed:

- cvar:     CVaR potential (alpha 0.9) on UKF-predicted obstacles (mean + covariance) and on
            neighbours' shared plans rolled forward by one UKF step (eq:ukf_neighbor);
- cc:       chance-constraint potential on the same predictions;
- baseline: distance potential on the latest obstacle measurement held over the horizon
            (no prediction, no covariance) and on the neighbours' shared plans.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field, replace
from typing import Any

import torch
from torch import Tensor

from groundstation.errors import InputError
from groundstation.experiments.batch_sim import SimResult, simulate
from groundstation.experiments.collision_scenarios import FieldGeometry, ObstacleField, scenario_counts
from groundstation.planner import PlannerConfig
from groundstation.prediction import NeighbourPredictionConfig, roll_forward_shared_trajectory

METHODS = ("cvar", "cc", "baseline")

# paper Table "Comprehensive Performance" (survival and utilisation as fractions)
PAPER_COLLISION: list[dict[str, Any]] = [
    {"scenario": s, "method": m, "survival_mean": sm, "survival_std": ss, "margin_m": mg, "utilisation": u, "energy_j": e, "path_m": p}
    for s, m, sm, ss, mg, u, e, p in [
        ("static", "cvar", 1.000, 0.000, 1.66, 0.271, 166.6, 50.9),
        ("static", "cc", 1.000, 0.000, 1.68, 0.250, 149.7, 50.0),
        ("static", "baseline", 0.994, 0.024, 1.72, 0.203, 105.0, 49.5),
        ("mixed", "cvar", 0.998, 0.014, 1.65, 0.291, 197.1, 52.4),
        ("mixed", "cc", 0.989, 0.033, 1.69, 0.262, 166.1, 50.5),
        ("mixed", "baseline", 0.988, 0.032, 1.74, 0.212, 109.2, 49.8),
        ("dynamic", "cvar", 0.996, 0.020, 1.65, 0.297, 213.3, 51.8),
        ("dynamic", "cc", 0.981, 0.043, 1.68, 0.259, 168.2, 50.4),
        ("dynamic", "baseline", 0.964, 0.048, 1.73, 0.219, 120.3, 50.1),
    ]
]

# the neighbours' shared plans are re-planned every cycle: their own model f_j deviates little
NEIGHBOUR_PREDICTION = NeighbourPredictionConfig(acceleration_std=0.5, position_std=0.02, velocity_std=0.05)


@dataclass(frozen=True)
class CollisionProtocol:
    """What one benchmark run fixes (EVALUATION.md Experiment 3 defaults)."""

    trials: int = 50
    steps: int = 350
    samples: int = 1024
    horizon: int = 15
    dt: float = 0.1
    seed: int = 0
    device: str = "cpu"
    cvar_samples: int = 32
    geometry: FieldGeometry = field(default_factory=FieldGeometry)

    def describe(self) -> dict[str, Any]:
        g = self.geometry
        return {
            "agents": g.agents, "trials": self.trials, "steps": self.steps, "samples": self.samples, "horizon": self.horizon,
            "dt": self.dt, "seed": self.seed, "cvar_samples": self.cvar_samples, "goal_x_m": g.goal_x,
            "measurement_std_m": g.measurement_std, "agent_radius_m": 0.2,
        }


def planner_config(method: str, protocol: CollisionProtocol, *, alpha: float = 0.9) -> PlannerConfig:
    """The planner of one method: goal attraction through the boundary potential, effort, collision term."""
    if method not in METHODS:
        raise InputError(f"expected one of {', '.join(METHODS)}, found {method!r}", where="method")
    collision = {
        "cvar": {"potential": "cvar", "alpha": alpha, "samples": protocol.cvar_samples},
        "cc": {"potential": "cc"},
        "baseline": {"potential": "baseline"},
    }[method]
    return PlannerConfig.from_mapping(
        {
            "samples": protocol.samples,
            "horizon": protocol.horizon,
            "dt": protocol.dt,
            "temperature": 1.0,
            "energies": ["boundary", "control_effort"],
            # linear only: a goal 50 m away must pull steadily, not quadratically
            "boundary": {"kappa": 0.0, "linear": 5.0},
            # exact Phi: the sampled grid's far-field approximation bends paths towards the goal's corners
            "sdf_grid_spacing": 0.0,
            "collision": collision,
            "seed": protocol.seed,
            "device": protocol.device,
        },
        where="collision.planner",
    )


def _neighbour_roll_forward(dt: float) -> Callable[[Tensor], tuple[Tensor, Tensor]]:
    def predict(shared: Tensor) -> tuple[Tensor, Tensor]:
        return roll_forward_shared_trajectory(shared, None, horizon_dt=dt, age=1, config=NEIGHBOUR_PREDICTION)

    return predict


def run_cell(
    scenario: str,
    method: str,
    protocol: CollisionProtocol,
    *,
    alpha: float = 0.9,
    dynamic_obstacles: int | None = None,
    on_step: Callable[[int], None] | None = None,
) -> tuple[SimResult, ObstacleField]:
    """All trials of one (scenario, method) cell as one batch."""
    cfg = planner_config(method, protocol, alpha=alpha)
    static, dynamic = scenario_counts(scenario, dynamic_obstacles)
    predicted = method != "baseline"
    world = ObstacleField.scenario(
        protocol.geometry, static, dynamic, protocol.trials, horizon=cfg.horizon, dt=cfg.dt, predict=predicted,
        seed=protocol.seed, device=cfg.device, dtype=cfg.torch_dtype,
    )
    start = protocol.geometry.start_positions(protocol.trials, device=cfg.device)
    result = simulate(
        cfg, protocol.geometry.goal(), start, protocol.steps, seed=protocol.seed, on_step=on_step, world=world,
        neighbour_prediction=_neighbour_roll_forward(cfg.dt) if predicted else None,
    )
    return result, world


def collision_metrics(result: SimResult, dt: float, max_accel: float) -> dict[str, float]:
    """Experiment 3's metrics of one batch (docs/collision.md defines each).

    survival: fraction of agents alive at the end, mean and std over trials; margin_m: mean over
    trials of the time-averaged mean nearest-neighbour centre distance of the living agents;
    utilisation: mean |u| / max_accel over living agent-steps; energy_j: integral of |u|^2 dt per
    agent (unit mass, m^2/s^3, the paper's "J"); path_m: distance flown per surviving agent.
    """
    alive = result.alive  # [T+1, B, N]
    n = alive.shape[-1]
    survival = alive[-1].double().sum(-1) / n  # [B]
    living = alive[:-1]  # [T, B, N] alive when the control was applied
    u = result.controls.double().norm(dim=-1)  # [T, B, N]
    steps_alive = living.double().sum(0)  # [B, N]
    util = (u / max_accel * living).sum((0, 2)) / living.double().sum((0, 2))
    energy = ((u**2 * dt) * living).sum(0)  # [B, N]
    energy_per_trial = energy.sum(-1) / (steps_alive > 0).double().sum(-1)
    pos = result.positions.double()  # [T+1, B, N, 2]
    hop = (pos[1:] - pos[:-1]).norm(dim=-1) * living  # [T, B, N]
    survivor = alive[-1]
    path = (hop.sum(0) * survivor).sum(-1) / survivor.double().sum(-1).clamp_min(1)
    nn = _mean_nearest_neighbour(pos[1:], alive[1:])  # [T, B]
    return {
        "survival_mean": float(survival.mean()),
        "survival_std": float(survival.std(unbiased=False)) if survival.numel() > 1 else 0.0,
        "margin_m": float(torch.nanmean(nn, dim=0).mean()),
        "min_separation_m": float(result.min_separation.double().nan_to_num(math.inf).min()),
        "utilisation": float(util.mean()),
        "energy_j": float(energy_per_trial.mean()),
        "path_m": float(path.mean()),
        "collisions_per_trial": float(result.collisions.double().mean()),
    }


def _mean_nearest_neighbour(pos: Tensor, alive: Tensor) -> Tensor:
    """Mean over living agents of the nearest living neighbour's centre distance, [T, B] (NaN with < 2 alive)."""
    d = torch.cdist(pos, pos)
    n = pos.shape[-2]
    blocked = torch.eye(n, dtype=torch.bool) | ~alive.unsqueeze(-1) | ~alive.unsqueeze(-2)
    nearest = d.masked_fill(blocked, math.inf).min(dim=-1).values
    ok = alive & torch.isfinite(nearest)
    return torch.where(ok, nearest, 0.0).sum(-1) / ok.double().sum(-1)


def run_collision(
    protocol: CollisionProtocol,
    scenarios: Sequence[str] = ("static", "mixed", "dynamic"),
    methods: Sequence[str] = METHODS,
    *,
    alpha: float = 0.9,
    on_step: Callable[[str, int], None] | None = None,
) -> list[dict[str, Any]]:
    """One row per (scenario, method) with the results-file fields of EVALUATION.md."""
    rows = []
    for scenario in scenarios:
        for method in methods:
            label = f"{scenario}/{method}"
            result, _ = run_cell(scenario, method, protocol, alpha=alpha, on_step=None if on_step is None else lambda t: on_step(label, t))
            cfg = planner_config(method, protocol, alpha=alpha)
            rows.append(
                {"scenario": scenario, "method": method, "trials": protocol.trials, **({"alpha": alpha} if method == "cvar" else {}),
                 **collision_metrics(result, cfg.dt, cfg.dynamics.control_scale[0])}
            )
    return rows


def scaled_protocol(protocol: CollisionProtocol, **changes: Any) -> CollisionProtocol:
    """A copy with some fields replaced."""
    return replace(protocol, **changes)
