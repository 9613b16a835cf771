"""Planner speed with CVaR collision avoidance (EVALUATION.md "Planner speed", swarm setting with risk).

The `swarm_cvar` configuration: 30 agents, K = 1024, H = 15, the Experiment 3 planner (goal,
control effort, CVaR on the nearest neighbours' rolled-forward plans and on 20 UKF-tracked dynamic
obstacles). The reference (`reference_cycle`) is Algorithm 1 written the obvious way, kept here and
not in the product: a Python loop over agents, a loop over the horizon, and at every step a loop
over every entity, each drawing its N_s samples and sorting every rollout's costs (no culling, no
candidate selection). Given the same noise both return the same controls
(tests/test_collision_planner.py). `gs bench planner` calls `time_cvar_setting`.
"""

from __future__ import annotations

import statistics
from dataclasses import dataclass
from typing import Any

import torch
from torch import Tensor

from groundstation.experiments.collision import CollisionProtocol, NEIGHBOUR_PREDICTION, planner_config
from groundstation.experiments.collision_scenarios import FieldGeometry, ObstacleField
from groundstation.experiments.planner_speed import time_cycles, time_ms
from groundstation.planner import GrfMppi, PlannerConfig, PlanningContext, neighbour_entities
from groundstation.planner.energies.cvar import standard_normal_draws, tail_count, violation_cost
from groundstation.planner.energies.risk_pairs import cholesky_2x2
from groundstation.planner.sampler import sample_perturbations
from groundstation.prediction import roll_forward_shared_trajectory

NAME = "swarm_cvar"


@dataclass
class CvarScene:
    """The swarm in the middle of the Dynamic field: plans shared, obstacles tracked for a while."""

    cfg: PlannerConfig
    state: Tensor  # [1, N, nx]
    context: PlanningContext


def make_cvar_scene(agents: int = 30, samples: int = 1024, horizon: int = 15, obstacles: int = 20, *, seed: int = 0,
                    device: str = "cpu") -> CvarScene:
    """Agents in their start block moved into the obstacle field, 20 dynamic obstacles tracked for 2 s."""
    geometry = FieldGeometry(agents=agents)
    protocol = CollisionProtocol(trials=1, samples=samples, horizon=horizon, seed=seed, device=device, geometry=geometry)
    cfg = planner_config("cvar", protocol)
    world = ObstacleField.scenario(geometry, 0, obstacles, 1, horizon=horizon, dt=cfg.dt, predict=True, seed=seed, device=device,
                          dtype=cfg.torch_dtype)
    for _ in range(20):
        world.observe()
        world.advance()
    seen = world.observe()
    pos = geometry.start_positions(1, device=device) + torch.tensor([20.0, 0.0], device=device)
    velocity = torch.tensor([1.2, 0.0], device=device).expand_as(pos)
    state = cfg.dynamics.state_from(pos, velocity)
    steps = torch.arange(horizon + 1, device=device, dtype=pos.dtype).view(1, 1, -1, 1) * cfg.dt
    shared = pos.unsqueeze(2) + velocity.unsqueeze(2) * steps  # last cycle's plans: straight ahead
    plans, cov = roll_forward_shared_trajectory(shared, None, horizon_dt=cfg.dt, age=1, config=NEIGHBOUR_PREDICTION)
    neighbours = neighbour_entities(pos, plans, None, cfg.sensing_radius, cfg.max_neighbours, cfg.agent_radius, shared_cov=cov)
    goal = geometry.goal()
    return CvarScene(cfg, state, PlanningContext(pattern=goal, occupants=pos, neighbours=neighbours, obstacles=seen))


def _entity_cvar(p: Tensor, mean: Tensor, cov: Tensor | None, r_ref: float, draws: Tensor, cfg: PlannerConfig) -> Tensor:
    """psi^CVaR of rollout positions p [K, 2] against one entity N(mean [2], cov [2, 2]) -> [K], by sorting."""
    g = cfg.collision
    samples = mean + (draws @ cholesky_2x2(cov).T if cov is not None else torch.zeros_like(draws))  # [N_s, 2]
    costs = violation_cost(r_ref - torch.cdist(p, samples), g.kappa_1, g.kappa_2)  # [K, N_s]
    worst = costs.sort(dim=1, descending=True).values[:, : tail_count(draws.shape[0], g.alpha)]
    return g.kappa_cvar * worst.mean(dim=1)


def reference_cycle(cfg: PlannerConfig, state: Tensor, context: PlanningContext, candidates: Tensor, agents: range | None = None) -> Tensor:
    """Algorithm 1 per agent with the CVaR potential on every entity: state [N, nx], candidates [N, H, K, nu] -> u* [n, H, nu].

    Terms: boundary (goal) and control effort of cfg.energies, CVaR (cfg.collision) on every valid
    neighbour and obstacle of `context` (B = 1).
    """
    dyn, h, dt = cfg.dynamics, cfg.horizon, cfg.dt
    b_g, e_g = cfg.boundary, cfg.control_effort
    draws = standard_normal_draws(cfg.collision.samples, seed=cfg.seed, dtype=state.dtype, device=state.device)
    scale = torch.tensor(dyn.control_scale, dtype=state.dtype, device=state.device)
    out = []
    for i in agents if agents is not None else range(state.shape[0]):
        u = dyn.clamp_control(candidates[i])  # [H, K, nu]
        x = state[i].expand(u.shape[1], -1)
        cost = torch.zeros(u.shape[1], dtype=state.dtype, device=state.device)
        entities = []
        for e in context.collision_entities:
            row = 0 if e.mean.shape[1] == 1 else i
            for j in range(e.count):
                if bool(e.valid[0, row, j]):
                    cov = None if e.cov is None else e.cov[0, row, j]
                    r_ref = cfg.agent_radius + float(e.radius[0, row, j]) + cfg.collision.margin
                    entities.append((e.mean[0, row, j], cov, r_ref))
        for t in range(h):
            x = dyn.advance(x, u[t], dt)
            p = dyn.position(x)  # [K, 2]
            if "boundary" in cfg.energies:
                phi_b = torch.relu(context.pattern.sdf(p) + b_g.margin)
                cost += b_g.weight * (b_g.kappa * phi_b**2 + b_g.linear * phi_b)
            if "control_effort" in cfg.energies:
                cost += e_g.weight * ((u[t] / scale) ** 2).sum(dim=1)
            for mean, cov, r_ref in entities:
                cost += _entity_cvar(p, mean[t + 1], None if cov is None else cov[t + 1], r_ref, draws, cfg)
        w = torch.softmax(-(cost - cost.min()) / cfg.temperature, dim=0)
        out.append(torch.einsum("k,hku->hu", w, u))
    return torch.stack(out)


def time_cvar_setting(*, repeats: int = 10, reference_agents: int | None = None, device: str = "cpu") -> dict[str, Any]:
    """Median ms of one swarm cycle of ours (after 2 warm-up cycles) and of the reference, scaled to 30 agents.

    Row fields as planner_speed.time_setting's (EVALUATION.md planner rows), config `swarm_cvar`.
    """
    scene = make_cvar_scene(device=device)
    planner = GrfMppi(scene.cfg)
    ours = time_cycles(planner, scene.state, scene.context, repeats)
    agents = scene.state.shape[1]
    timed = min(reference_agents or 3, agents)
    noise = sample_perturbations(1, agents, scene.cfg.samples, scene.cfg.horizon, planner.noise_std, planner.generator)[0]
    with torch.inference_mode():
        ref = time_ms(lambda: reference_cycle(scene.cfg, scene.state[0], scene.context, noise, range(timed)),
                      max(1, min(3, repeats)))
    ours_ms, ref_ms = statistics.median(ours), statistics.median(ref) * agents / timed
    return {
        "config": NAME, "agents": agents, "samples": scene.cfg.samples, "horizon": scene.cfg.horizon, "dt": scene.cfg.dt,
        "device": str(planner.device), "threads": torch.get_num_threads(), "ours_ms": ours_ms, "ours_ms_min": min(ours),
        "reference_ms": ref_ms, "reference_agents_timed": timed, "speedup": ref_ms / ours_ms,
        "collision": "cvar", "cvar_samples": scene.cfg.collision.samples, "dynamic_obstacles": scene.context.obstacles.count,
        "neighbours": scene.context.neighbours.count,
    }


__all__ = ["NAME", "make_cvar_scene", "reference_cycle", "time_cvar_setting"]
