"""Experiment 2: self-healing under agent loss (paper Table "Formation Self-Healing").

30 agents form the A pattern as in Experiment 1; before step 60 (t = 6 s) 10, 20 or 50 % of them
(3, 6, 15) are removed at random and the run goes on for 60 more steps. The pattern is resized
elastically (s = sqrt(N / N_ref)) and the metrics follow the current pattern. Pre-loss: mean of
steps 55-59; final: mean of the last 5 steps; 10 trials each. The three loss levels of one method
run as one batch (3 x trials problems), so each step is one planner call.
"""

from __future__ import annotations

import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import Any

import torch

from groundstation.experiments.batch_sim import Removal, SimResult, random_positions, simulate
from groundstation.experiments.formation import METHODS, FormationProtocol, centred_pattern, method_config
from groundstation.experiments.results import markdown_table, number, percent

LOSSES = (0.1, 0.2, 0.5)

# paper Table "Formation Self-Healing": loss -> method -> (pre cov, final cov, final cov std, pre unif, final unif, final unif std)
PAPER: dict[tuple[float, str], tuple[float, float, float, float, float, float]] = {
    (0.1, "attraction"): (0.975, 0.971, 0.005, 0.738, 0.737, 0.019),
    (0.1, "repulsion"): (0.899, 0.892, 0.011, 0.695, 0.696, 0.016),
    (0.1, "baseline"): (0.907, 0.919, 0.013, 0.722, 0.737, 0.026),
    (0.2, "attraction"): (0.975, 0.965, 0.004, 0.738, 0.724, 0.030),
    (0.2, "repulsion"): (0.899, 0.885, 0.017, 0.695, 0.677, 0.033),
    (0.2, "baseline"): (0.907, 0.906, 0.016, 0.722, 0.730, 0.030),
    (0.5, "attraction"): (0.975, 0.939, 0.015, 0.738, 0.757, 0.033),
    (0.5, "repulsion"): (0.899, 0.833, 0.021, 0.695, 0.679, 0.047),
    (0.5, "baseline"): (0.907, 0.831, 0.021, 0.722, 0.706, 0.036),
}


@dataclass(frozen=True)
class HealingProtocol:
    """Experiment 2 as EVALUATION.md fixes it (defaults) or as the CLI overrides it."""

    formation: FormationProtocol = FormationProtocol(steps=120)
    pattern: str = "A"
    loss_step: int = 60
    pre_window: tuple[int, int] = (55, 60)  # steps 55-59
    losses: tuple[float, ...] = LOSSES


def removed_agents(loss: float, agents: int) -> int:
    """Agents removed at a loss fraction: round(loss x N) (3, 6, 15 of 30)."""
    return round(loss * agents)


def _stats(x: torch.Tensor) -> tuple[float, float]:
    x = x.double()
    return float(x.mean()), float(x.std()) if x.numel() > 1 else 0.0


def run_healing(
    protocol: HealingProtocol,
    methods: Sequence[str] = METHODS,
    *,
    on_step: Callable[[str, int], None] | None = None,
) -> tuple[list[dict[str, Any]], dict[str, SimResult]]:
    """One batch per method holding every loss level x trial -> (rows, raw runs for plots)."""
    f = protocol.formation
    if not 0 <= protocol.pre_window[0] < protocol.pre_window[1] <= protocol.loss_step < f.steps:
        raise ValueError(f"the loss step {protocol.loss_step} and window {protocol.pre_window} must fall inside {f.steps} steps")
    pattern = centred_pattern(protocol.pattern, f.agents, f.area_per_agent)
    start = random_positions(f.trials, f.agents, f.workspace / 2, f.min_start_distance, f.seed)
    levels = len(protocol.losses)
    starts = start.repeat(levels, 1, 1)  # problem l * trials + b: loss level l, trial b
    counts = tuple(removed_agents(loss, f.agents) for loss in protocol.losses for _ in range(f.trials))
    rows, runs = [], {}
    for method in methods:
        cfg = method_config(method, f)
        tick = (lambda t, m=method: on_step(m, t)) if on_step else None
        began = time.perf_counter()
        result = simulate(cfg, pattern, starts, f.steps, removal=Removal(protocol.loss_step, counts),
                          process_noise_std=f.process_noise_std, seed=f.seed, on_step=tick)
        lo, hi = protocol.pre_window
        for level, loss in enumerate(protocol.losses):
            trials = slice(level * f.trials, (level + 1) * f.trials)
            pre_cov, pre_cov_std = _stats(result.coverage[lo:hi, trials].mean(dim=0))
            fin_cov, fin_cov_std = _stats(result.coverage[-f.final_steps:, trials].mean(dim=0))
            pre_unif, pre_unif_std = _stats(result.uniformity[lo:hi, trials].mean(dim=0))
            fin_unif, fin_unif_std = _stats(result.uniformity[-f.final_steps:, trials].mean(dim=0))
            rows.append({
                "pattern": protocol.pattern, "method": method, "loss": loss, "trials": f.trials,
                "removed_agents": removed_agents(loss, f.agents),
                "pre_coverage_mean": pre_cov, "pre_coverage_std": pre_cov_std,
                "final_coverage_mean": fin_cov, "final_coverage_std": fin_cov_std,
                "pre_uniformity_mean": pre_unif, "pre_uniformity_std": pre_unif_std,
                "final_uniformity_mean": fin_unif, "final_uniformity_std": fin_unif_std,
                "min_separation_m": float(result.min_separation[:, trials].min()),
                "collisions": int(result.collisions[trials].sum()),
                "wall_time_s": time.perf_counter() - began,
            })
        runs[method] = result
    return rows, runs


def paper_rows(methods: Sequence[str], losses: Sequence[float]) -> list[dict[str, Any]]:
    out = []
    for loss in losses:
        for m in methods:
            if (loss, m) in PAPER:
                pre_c, fin_c, fin_c_std, pre_u, fin_u, fin_u_std = PAPER[(loss, m)]
                out.append({"pattern": "A", "method": m, "loss": loss, "pre_coverage_mean": pre_c, "final_coverage_mean": fin_c,
                            "final_coverage_std": fin_c_std, "pre_uniformity_mean": pre_u, "final_uniformity_mean": fin_u,
                            "final_uniformity_std": fin_u_std})
    return out


def healing_markdown(rows: Sequence[dict[str, Any]], command: str, protocol: HealingProtocol, cfg_note: str) -> str:
    table = []
    for r in rows:
        paper = PAPER.get((r["loss"], r["method"]))
        table.append([
            f"{100 * r['loss']:.0f}% ({r['removed_agents']})", r["method"],
            percent(r["pre_coverage_mean"], r["pre_coverage_std"]), percent(paper[0]) if paper else "–",
            percent(r["final_coverage_mean"], r["final_coverage_std"]), percent(paper[1], paper[2]) if paper else "–",
            percent(r["pre_uniformity_mean"], r["pre_uniformity_std"]), percent(paper[3]) if paper else "–",
            percent(r["final_uniformity_mean"], r["final_uniformity_std"]), percent(paper[4], paper[5]) if paper else "–",
            number(r["min_separation_m"], 3), str(r["collisions"]),
        ])
    header = ["loss", "method", "pre cov. % (ours)", "pre cov. % (paper)", "final cov. % (ours)", "final cov. % (paper)",
              "pre unif. % (ours)", "pre unif. % (paper)", "final unif. % (ours)", "final unif. % (paper)",
              "min sep. (m)", "collisions"]
    f = protocol.formation
    return "\n".join([
        "# Experiment 2: self-healing",
        "",
        f"Command: `{command}`",
        "",
        f"Pattern {protocol.pattern}, {f.agents} agents, {f.trials} trials per loss level, agents removed before step "
        f"{protocol.loss_step}, {f.steps} steps in all, K = {f.samples}, H = {f.horizon}. Pre-loss: mean of steps "
        f"{protocol.pre_window[0]}-{protocol.pre_window[1] - 1}; final: mean of the last {f.final_steps} steps; ± the std across trials.",
        "",
        markdown_table(header, table),
        "",
        cfg_note,
    ])
