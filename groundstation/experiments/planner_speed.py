"""Planner speed: one swarm planning cycle of ours against a straightforward Algorithm 1.

The reference (`reference_cycle`) is the paper's Algorithm 1 written the obvious way, kept here and
not in the product: every agent plans alone (a Python loop over agents), its K rollouts advance in a
Python loop over the horizon, and at every rollout state it evaluates the same energy terms as ours:
the exact pattern SDF, the unoccupied-region attraction summed over ALL unoccupied grid points,
the distance collision potential against ALL other agents' shared plans, the control effort and
the hover (velocity) cost.
Ours batches every agent and sample, samples the SDF once on a grid, reads the attraction from a
per-cycle field and keeps the nearest `max_neighbours` neighbours. Given the same noise and the
settings that make the two compute the same thing (exact SDF and attraction, every neighbour),
the two return the same controls (tests/test_planner_reference.py); the benchmark also reports
how far the fast approximations move the attraction energy and Phi.
"""

from __future__ import annotations

import statistics
import time
from collections.abc import Callable
from dataclasses import dataclass, replace
from typing import Any

import torch
from torch import Tensor

from groundstation.experiments.batch_sim import random_positions
from groundstation.experiments.formation import FORMATION_PLANNER, METHOD_ENERGIES, centred_pattern
from groundstation.experiments.results import markdown_table, number
from groundstation.patterns import Pattern, inside_lattice
from groundstation.planner import (
    GrfMppi,
    PlannerConfig,
    PlanningContext,
    hold_plans,
    neighbour_entities,
    rollout,
)
from groundstation.planner.energies import attraction
from groundstation.planner.sampled_pattern import SampledPattern
from groundstation.planner.sampler import sample_perturbations


@dataclass(frozen=True)
class SpeedSetting:
    """One timed configuration (EVALUATION.md, "Planner speed")."""

    name: str
    agents: int
    samples: int
    horizon: int
    dt: float


SETTINGS = (
    SpeedSetting("swarm", agents=30, samples=1024, horizon=15, dt=0.1),
    SpeedSetting("paper_simulation", agents=30, samples=10000, horizon=15, dt=0.1),
    SpeedSetting("paper_onboard", agents=1, samples=2000, horizon=7, dt=0.2),
)


def reference_cycle(
    cfg: PlannerConfig,
    state: Tensor,
    pattern: Pattern,
    occupants: Tensor,
    plans: Tensor,
    candidates: Tensor,
    agents: range | None = None,
) -> Tensor:
    """Algorithm 1 for each agent separately.

    state [N, nx], occupants [M, 2], plans [N, H+1, 2] (every agent's shared plan, aligned to now),
    candidates U = Ubar + eps [N, H, K, nu] -> the optimal sequences u* [len(agents), H, nu].
    Terms: the boundary, attraction, control effort and velocity of cfg.energies plus cfg.collision (distance).
    """
    dyn, h, dt = cfg.dynamics, cfg.horizon, cfg.dt
    b_g, a_g, e_g, c_g = cfg.boundary, cfg.attraction, cfg.control_effort, cfg.collision
    # ComputeUnoccupiedRegions(Phi, {p_j}): inside grid points that no agent occupies
    grid = inside_lattice(pattern, a_g.grid_spacing, device=state.device, dtype=state.dtype)
    occupied = (torch.cdist(grid, occupants) <= a_g.r_occupy).any(dim=1)
    unoccupied = grid[~occupied]
    scale = torch.tensor(dyn.control_scale, dtype=state.dtype, device=state.device)
    out = []
    for i in agents if agents is not None else range(state.shape[0]):
        u = dyn.clamp_control(candidates[i])  # [H, K, nu]
        x = state[i].expand(u.shape[1], -1)
        others = [j for j in range(state.shape[0]) if j != i]
        cost = torch.zeros(u.shape[1], dtype=state.dtype, device=state.device)
        for t in range(h):
            x = dyn.step(x, u[t], dt)
            p = dyn.position(x)  # [K, 2]
            if "boundary" in cfg.energies:
                phi_b = torch.relu(pattern.sdf(p) + b_g.margin)
                cost += b_g.weight * (b_g.kappa * phi_b**2 + b_g.linear * phi_b)
            if "attraction" in cfg.energies and unoccupied.shape[0] > 0:
                w = torch.softmax(-torch.cdist(p, unoccupied) ** 2 / (2 * a_g.bandwidth**2), dim=1)
                cost += a_g.gain * (w @ unoccupied - p).norm(dim=1)
            if "control_effort" in cfg.energies:
                cost += e_g.weight * ((u[t] / scale) ** 2).sum(dim=1)
            if "velocity" in cfg.energies:
                cost += cfg.velocity.weight * (dyn.velocity(x) ** 2).sum(dim=1) / cfg.velocity.scale**2
            if c_g is not None and others:
                d = torch.cdist(p, plans[others, t + 1])  # [K, N-1]
                contact = 2 * cfg.agent_radius
                cost += (c_g.gain * torch.relu(contact + c_g.margin - d) ** 2).sum(dim=1) + c_g.crash_penalty * (d < contact).any(dim=1)
        w = torch.softmax(-(cost - cost.min()) / cfg.temperature, dim=0)
        out.append(torch.einsum("k,hku->hu", w, u))
    return torch.stack(out)


@dataclass
class Scene:
    """A mid-formation swarm: agents scattered over and around the A pattern, holding still."""

    cfg: PlannerConfig
    pattern: Pattern
    state: Tensor  # [1, N, nx]
    context: PlanningContext
    plans: Tensor  # [1, N, H+1, 2]


def make_scene(setting: SpeedSetting, seed: int = 0, device: str = "cpu") -> Scene:
    data = {**FORMATION_PLANNER, "energies": list(METHOD_ENERGIES["attraction"]), "samples": setting.samples,
            "horizon": setting.horizon, "dt": setting.dt, "seed": seed, "device": device}
    cfg = PlannerConfig.from_mapping(data)
    pattern = centred_pattern("A", 30, 0.6)
    pos = random_positions(1, setting.agents, 3.0, 0.5, seed, device=device)
    state = cfg.dynamics.state_from(pos, torch.zeros_like(pos))
    plans = hold_plans(pos, setting.horizon)
    neighbours = neighbour_entities(pos, plans, None, cfg.sensing_radius, cfg.max_neighbours, cfg.agent_radius)
    return Scene(cfg, pattern, state, PlanningContext(pattern=pattern, occupants=pos, neighbours=neighbours), plans)


def time_ms(fn: Callable[[], Any], repeats: int) -> list[float]:
    """Wall ms of each of `repeats` calls of fn."""
    out = []
    for _ in range(repeats):
        began = time.perf_counter()
        fn()
        out.append(1000 * (time.perf_counter() - began))
    return out


def time_cycles(planner: GrfMppi, state: Tensor, context: PlanningContext, repeats: int) -> list[float]:
    """ms of each of `repeats` planning cycles on (state, context), after 2 warm-up cycles."""
    for _ in range(2):
        planner.step(state, context)
    return time_ms(lambda: planner.step(state, context), repeats)


def timed_cycles(setting: SpeedSetting, repeats: int, device: str = "cpu") -> tuple[list[float], Scene, GrfMppi]:
    """ms of each of `repeats` cycles of ours on the setting's scene, after 2 warm-up cycles; the scene and planner."""
    scene = make_scene(setting, device=device)
    planner = GrfMppi(scene.cfg)
    return time_cycles(planner, scene.state, scene.context, repeats), scene, planner


def time_setting(setting: SpeedSetting, *, repeats: int = 10, reference_agents: int | None = None, device: str = "cpu") -> dict[str, Any]:
    """Median ms of one cycle of ours (after 2 warm-up cycles) and of the reference.

    The reference is timed on `reference_agents` agents (all by default) and scaled linearly to the
    swarm: its agents are independent loops, so its time is exactly proportional to their number.
    """
    ours, scene, planner = timed_cycles(setting, repeats, device)
    timed = min(reference_agents or setting.agents, setting.agents)
    noise = sample_perturbations(1, setting.agents, setting.samples, setting.horizon, planner.noise_std, planner.generator)[0]
    with torch.inference_mode():
        ref = time_ms(lambda: reference_cycle(scene.cfg, scene.state[0], scene.pattern, scene.context.occupants[0],
                                              scene.plans[0], noise, range(timed)), max(1, min(3, repeats)))
    ours_ms, ref_ms = statistics.median(ours), statistics.median(ref) * setting.agents / timed
    return {
        "config": setting.name, "agents": setting.agents, "samples": setting.samples, "horizon": setting.horizon,
        "dt": setting.dt, "device": str(planner.device), "threads": torch.get_num_threads(),
        "ours_ms": ours_ms, "ours_ms_min": min(ours), "reference_ms": ref_ms, "reference_agents_timed": timed,
        "speedup": ref_ms / ours_ms,
    }


ERROR_SETTING = SpeedSetting("swarm_error", agents=30, samples=128, horizon=15, dt=0.1)


def approximation_error(setting: SpeedSetting = ERROR_SETTING, device: str = "cpu") -> dict[str, Any]:
    """How far the per-cycle field and the sampled SDF are from the exact terms, at one cycle's rollout states.

    The swarm scene with K = 128 (the exact attraction is the slow part: 30 x 128 x 15 states
    against every unoccupied point).
    """
    scene = make_scene(setting, device=device)
    planner = GrfMppi(scene.cfg)
    gen = torch.Generator(device=device).manual_seed(1)
    with torch.inference_mode():
        noise = sample_perturbations(1, setting.agents, setting.samples, setting.horizon, planner.noise_std, gen)
        samples = rollout(scene.cfg.dynamics, scene.state, noise, scene.cfg.dt)
        field = attraction.energy(samples, scene.context, scene.cfg) / scene.cfg.attraction.gain  # |a| [B, N, K, H]
        exact_cfg = scene.cfg.with_(attraction=replace(scene.cfg.attraction, method="exact"))
        exact = attraction.energy(samples, scene.context, exact_cfg) / scene.cfg.attraction.gain
        sampled = SampledPattern.sample(scene.pattern, scene.cfg.sdf_grid_spacing, 1.0, device=planner.device, dtype=planner.dtype)
        phi_exact = scene.pattern.sdf(samples.step_positions)
        phi_grid = sampled.sdf(samples.step_positions)
        # what the approximations do to the plan: the same candidates scored both ways
        costs = {}
        for name, cfg in (("fast", scene.cfg), ("exact", exact_cfg.with_(sdf_grid_spacing=0.0))):
            p = GrfMppi(cfg)
            plan = p.optimise(scene.state, scene.context, noise)
            costs[name] = plan.control
    err = (field - exact).abs()
    inside = phi_exact.abs() < 0.5  # near the boundary, where the boundary term acts
    return {
        "attraction_abs_error_max_m": float(err.max()),
        "attraction_abs_error_mean_m": float(err.mean()),
        "attraction_abs_error_p99_m": float(torch.quantile(err.flatten()[: 1 << 24].float(), 0.99)),
        "attraction_mean_m": float(exact.mean()),
        "sdf_abs_error_max_m": float((phi_grid - phi_exact).abs().max()),
        "sdf_abs_error_near_boundary_max_m": float((phi_grid - phi_exact).abs()[inside].max()),
        "first_control_difference_max": float((costs["fast"] - costs["exact"]).norm(dim=-1).max()),
        "first_control_exact_mean": float(costs["exact"].norm(dim=-1).mean()),
        "rollout_states": int(field.numel()),
        "samples": setting.samples,
    }


def planner_markdown(rows: list[dict[str, Any]], error: dict[str, Any], command: str) -> str:
    table = [[r["config"], str(r["agents"]), str(r["samples"]), str(r["horizon"]), number(r["dt"], 1), r["device"],
              str(r["threads"]), number(r["ours_ms"], 1), number(r["reference_ms"], 0),
              f"{r['reference_agents_timed']}/{r['agents']}", number(r["speedup"], 1)] for r in rows]
    header = ["config", "agents", "K", "H", "dt (s)", "device", "threads", "ours (ms)", "reference (ms)", "ref. agents timed", "speedup"]
    return "\n".join([
        "# Planner speed",
        "",
        f"Command: `{command}`",
        "",
        "One planning cycle of the whole swarm (attraction, boundary, control effort and distance collision terms). "
        "Ours: median over repeats after 2 warm-up cycles. Reference: Algorithm 1 with Python loops over agents and "
        "horizon, exact SDF, attraction over every unoccupied grid point, every neighbour; timed on the agents shown "
        "and scaled linearly to the swarm.",
        "",
        markdown_table(header, table),
        "",
        "Approximation error of the fast terms at one cycle's rollout states "
        f"({error['rollout_states']} states: the swarm scene with K = {error['samples']}):",
        "",
        markdown_table(["quantity", "value"], [
            ["attraction, norm of a: max abs error (m)", number(error["attraction_abs_error_max_m"], 4)],
            ["attraction, norm of a: 99th percentile abs error (m)", number(error["attraction_abs_error_p99_m"], 4)],
            ["attraction, norm of a: mean abs error (m)", number(error["attraction_abs_error_mean_m"], 5)],
            ["attraction, norm of a: mean value (m)", number(error["attraction_mean_m"], 3)],
            ["Phi: max abs error within 0.5 m of the boundary (m)", number(error["sdf_abs_error_near_boundary_max_m"], 4)],
            ["Phi: max abs error anywhere (m)", number(error["sdf_abs_error_max_m"], 4)],
            ["first control: max difference fast vs exact (m/s^2)", number(error["first_control_difference_max"], 4)],
            ["first control: mean magnitude (m/s^2)", number(error["first_control_exact_mean"], 3)],
        ]),
    ])


__all__ = ["SETTINGS", "SpeedSetting", "approximation_error", "planner_markdown", "reference_cycle", "time_setting"]
