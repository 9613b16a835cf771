"""Experiment 1: density-guided formation (paper Table "Density Field Formation Control").

30 agents of radius 0.2 m start uniformly at random in a 12 x 12 m workspace (no two closer than
0.5 m) and form a centred pattern of 30 x 0.6 m^2 in 100 steps of 0.1 s; 10 trials (seeds 0..9);
metrics are the mean of the final 5 steps. Methods differ only in the density term:
attraction (eq:psi_attract), repulsion (eq:psi_meanshift), baseline (none: boundary and collision only).
All trials of one (pattern, method) are one batch, so each step is one planner call.
"""

from __future__ import annotations

import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import Any

import torch

from groundstation.errors import InputError
from groundstation.experiments.batch_sim import SimResult, random_positions, simulate
from groundstation.experiments.results import markdown_table, number, percent
from groundstation.metrics import convergence_step
from groundstation.patterns import Pattern, build_pattern
from groundstation.planner import PlannerConfig

PATTERNS = ("circle", "square", "star", "A", "8")
METHODS = ("attraction", "repulsion", "baseline")

# the unary terms of each method; every method keeps the boundary, control effort and collision terms
METHOD_ENERGIES: dict[str, tuple[str, ...]] = {
    "attraction": ("boundary", "attraction", "control_effort", "velocity"),
    "repulsion": ("boundary", "repulsion", "control_effort", "velocity"),
    "baseline": ("boundary", "control_effort", "velocity"),
}

# Gains used for every pattern and method (tuning: docs/results.md). The density terms are the
# only difference between methods; repulsion's gain and bandwidth were tuned on its own.
FORMATION_PLANNER: dict[str, Any] = {
    "samples": 1024,
    "horizon": 15,
    "dt": 0.1,
    "temperature": 0.05,
    "noise_std": [1.5, 1.5],
    "sensing_radius": 3.0,
    "max_neighbours": 8,
    "agent_radius": 0.2,
    "dynamics": {"model": "double_integrator", "max_speed": 1.5, "max_accel": 3.0},
    "boundary": {"weight": 1.0, "kappa": 10.0, "linear": 5.0, "margin": 0.1},
    "attraction": {"gain": 2.0, "bandwidth": 0.6, "r_occupy": 0.6, "grid_spacing": 0.1, "method": "field"},
    "repulsion": {"gain": 0.5, "bandwidth": 0.6},
    "control_effort": {"weight": 0.05},
    "velocity": {"weight": 1.5, "scale": 1.0},
    "collision": {"potential": "distance", "gain": 1000.0, "margin": 0.3, "crash_penalty": 1000.0},
}

# paper Table "Density Field Formation Control": (coverage, coverage std, uniformity, uniformity std, convergence steps)
PAPER: dict[tuple[str, str], tuple[float, float, float, float, float]] = {
    ("circle", "attraction"): (0.919, 0.009, 0.708, 0.043, 31.0),
    ("circle", "repulsion"): (0.847, 0.023, 0.655, 0.036, 26.5),
    ("circle", "baseline"): (0.859, 0.022, 0.694, 0.032, 26.5),
    ("square", "attraction"): (0.873, 0.019, 0.667, 0.027, 49.5),
    ("square", "repulsion"): (0.788, 0.022, 0.616, 0.028, 46.5),
    ("square", "baseline"): (0.780, 0.019, 0.647, 0.028, 46.0),
    ("star", "attraction"): (0.952, 0.008, 0.675, 0.038, 34.5),
    ("star", "repulsion"): (0.861, 0.021, 0.642, 0.018, 33.5),
    ("star", "baseline"): (0.864, 0.023, 0.677, 0.023, 33.5),
    ("A", "attraction"): (0.977, 0.005, 0.743, 0.033, 39.5),
    ("A", "repulsion"): (0.894, 0.014, 0.689, 0.016, 32.0),
    ("A", "baseline"): (0.911, 0.012, 0.728, 0.019, 34.0),
    ("8", "attraction"): (0.983, 0.003, 0.775, 0.040, 32.5),
    ("8", "repulsion"): (0.923, 0.009, 0.690, 0.022, 30.0),
    ("8", "baseline"): (0.929, 0.011, 0.742, 0.012, 30.0),
}


@dataclass(frozen=True)
class FormationProtocol:
    """Experiment 1 as EVALUATION.md fixes it (defaults) or as the CLI overrides it."""

    agents: int = 30
    trials: int = 10
    steps: int = 100
    samples: int = 1024
    horizon: int = 15
    seed: int = 0
    workspace: float = 12.0  # side of the square workspace (m)
    min_start_distance: float = 0.5
    area_per_agent: float = 0.6
    final_steps: int = 5
    process_noise_std: float = 0.1  # m/s^2 on each acceleration channel of the true dynamics
    device: str = "cpu"
    hover_weight: float | None = None  # overrides FORMATION_PLANNER's velocity.weight (sensitivity runs)


def method_config(method: str, protocol: FormationProtocol, base: dict[str, Any] | None = None) -> PlannerConfig:
    """The planner settings of one method under a protocol (samples, horizon, seed, device, hover weight from it)."""
    if method not in METHOD_ENERGIES:
        raise InputError(f"expected some of {', '.join(METHODS)}, found {method!r}", where="methods")
    data = {**(base or FORMATION_PLANNER), "energies": list(METHOD_ENERGIES[method])}
    data.update(samples=protocol.samples, horizon=protocol.horizon, seed=protocol.seed, device=protocol.device)
    if protocol.hover_weight is not None:
        data["velocity"] = {**data["velocity"], "weight": protocol.hover_weight}
    return PlannerConfig.from_mapping(data, where="planner")


def centred_pattern(name: str, agents: int, area_per_agent: float) -> Pattern:
    """A library pattern centred on the workspace, sized to agents x area_per_agent m^2."""
    return build_pattern({"name": name, "centre": [0.0, 0.0]}, agents=agents, area_per_agent=area_per_agent, where="patterns")


def summarise(result: SimResult, final_steps: int) -> dict[str, Any]:
    """Row fields of one batch: final-window means over trials (std across trials, ddof 1), convergence, safety."""
    cover = result.coverage[-final_steps:].mean(dim=0).double()  # [B]
    unif = result.uniformity[-final_steps:].mean(dim=0).double()
    score = result.pattern_score[-final_steps:].mean(dim=0).double()
    conv = convergence_step(result.coverage.T, final_steps=final_steps).double() + 1  # steps taken
    agents = result.alive.shape[-1]
    return {
        "trials": int(cover.numel()),
        "coverage_mean": float(cover.mean()),
        "coverage_std": _std(cover),
        "uniformity_mean": float(unif.mean()),
        "uniformity_std": _std(unif),
        "pattern_score_mean": float(score.mean()),
        "convergence_step": float(conv.mean()),
        "min_separation_m": float(result.min_separation.min()),
        "collisions": int(result.collisions.sum()),
        "survival": float(1 - result.collisions.double().mean() / agents),
    }


def _std(x: torch.Tensor) -> float:
    return float(x.std()) if x.numel() > 1 else 0.0


def run_formation(
    protocol: FormationProtocol,
    patterns: Sequence[str] = PATTERNS,
    methods: Sequence[str] = METHODS,
    *,
    on_step: Callable[[str, str, int], None] | None = None,
) -> tuple[list[dict[str, Any]], dict[tuple[str, str], SimResult]]:
    """All (pattern, method) batches -> (result rows, the raw runs for plots)."""
    start = random_positions(protocol.trials, protocol.agents, protocol.workspace / 2, protocol.min_start_distance, protocol.seed)
    rows, runs = [], {}
    for pattern_name in patterns:
        pattern = centred_pattern(pattern_name, protocol.agents, protocol.area_per_agent)
        for method in methods:
            cfg = method_config(method, protocol)
            tick = (lambda t, p=pattern_name, m=method: on_step(p, m, t)) if on_step else None
            began = time.perf_counter()
            result = simulate(cfg, pattern, start, protocol.steps, process_noise_std=protocol.process_noise_std, seed=protocol.seed, on_step=tick)
            rows.append({"pattern": pattern_name, "method": method, **summarise(result, protocol.final_steps), "wall_time_s": time.perf_counter() - began})
            runs[(pattern_name, method)] = result
    return rows, runs


def paper_rows(patterns: Sequence[str], methods: Sequence[str]) -> list[dict[str, Any]]:
    """The paper's numbers for the rows we ran (JSON "paper" list)."""
    out = []
    for p in patterns:
        for m in methods:
            if (p, m) in PAPER:
                cov, cov_std, unif, unif_std, conv = PAPER[(p, m)]
                out.append({"pattern": p, "method": m, "coverage_mean": cov, "coverage_std": cov_std,
                            "uniformity_mean": unif, "uniformity_std": unif_std, "convergence_step": conv})
    return out


def formation_markdown(rows: Sequence[dict[str, Any]], command: str, protocol: FormationProtocol, cfg_note: str) -> str:
    """The people's table: ours beside the paper's, per pattern and method."""
    table = []
    for r in rows:
        paper = PAPER.get((r["pattern"], r["method"]))
        table.append([
            r["pattern"], r["method"],
            percent(r["coverage_mean"], r["coverage_std"]), percent(paper[0], paper[1]) if paper else "–",
            percent(r["uniformity_mean"], r["uniformity_std"]), percent(paper[2], paper[3]) if paper else "–",
            number(r["convergence_step"], 1), number(paper[4], 1) if paper else "–",
            number(r["min_separation_m"], 3), str(r["collisions"]),
        ])
    header = ["pattern", "method", "coverage % (ours)", "coverage % (paper)", "uniformity % (ours)",
              "uniformity % (paper)", "conv. steps (ours)", "conv. steps (paper)", "min sep. (m)", "collisions"]
    return "\n".join([
        "# Experiment 1: formation",
        "",
        f"Command: `{command}`",
        "",
        f"{protocol.agents} agents, {protocol.trials} trials (seeds {protocol.seed}..{protocol.seed + protocol.trials - 1}), "
        f"{protocol.steps} steps of 0.1 s, K = {protocol.samples}, H = {protocol.horizon}; means over the final "
        f"{protocol.final_steps} steps, ± the std across trials.",
        "",
        markdown_table(header, table),
        "",
        cfg_note,
    ])
