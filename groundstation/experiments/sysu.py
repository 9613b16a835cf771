"""Experiment 5: the S-Y-S-U mission (paper "Comprehensive Evaluation of the Swarm Pattern Control").

30 agents carry moving patterns S, Y, S, U along a 120 x 20 m corridor with 15 static obstacles;
each phase ends when the pattern centre reaches its waypoint. Everything comes from the mission
file (default mission_files/sysu.yaml) through experiments.mission_sim; the trials of one run are
one batch and differ by their process and obstacle-measurement noise.

Coverage (EVALUATION.md: 0.05 m lattice, r_cover = 0.7 d_hex) is taken against the moving pattern
at its current centre, elastically sized to the living agents. A phase's `coverage_mean` is the
mean over its final `final_steps` steps (the formation as it reaches the waypoint: the paper's
snapshots "at the end of each phase"), averaged over trials; `coverage_phase_mean` is the mean
over the whole phase, the transition from the previous shape included.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import torch

from groundstation.experiments.mission_sim import MissionProtocol, MissionRun, phase_gains
from groundstation.experiments.results import markdown_table, number, percent

DEFAULT_MISSION = Path("mission_files/sysu.yaml")

# paper, Comprehensive Evaluation: coverage per phase, and 100 % survival over the 1050 steps
PAPER_COVERAGE = (("S1", "S", 0.986), ("Y", "Y", 0.970), ("S2", "S", 0.969), ("U", "U", 0.998))  # (phase, pattern, coverage)
PAPER_SURVIVAL = 1.0
PAPER_STEPS = 1050


@dataclass(frozen=True)
class SysuProtocol(MissionProtocol):
    """What one run fixes; the mission file fixes the rest (agents, obstacles, phases, planner gains)."""

    mission: Path = DEFAULT_MISSION
    final_steps: int = 10
    process_noise_std: float = 0.1  # m/s^2 on each acceleration channel of the true dynamics
    tracker_acceleration_std: float = 0.1  # m/s^2: the UKF's model noise; the posts stand still


def phase_rows(run: MissionRun, final_steps: int) -> list[dict[str, Any]]:
    """One row per phase: coverage (final window and whole phase), uniformity, pattern score, safety."""
    r = run.result
    agents = r.alive.shape[-1]
    rows = []
    for span in run.schedule.spans:
        window = slice(max(span.first, span.last + 1 - final_steps), span.last + 1)
        whole = slice(span.first, span.last + 1)
        cover = r.coverage[window].double().mean(dim=0)  # [B]
        survivors = r.alive[span.last + 1].double().sum(-1) / agents
        rows.append({
            "phase": span.name,
            "pattern": span.pattern_name,
            "trials": int(cover.numel()),
            "first_step": span.first,
            "last_step": span.last,
            "coverage_mean": float(cover.mean()),
            "coverage_std": _std(cover),
            "coverage_trials": [float(c) for c in cover],  # each trial's final-window mean, trial 0 first
            "coverage_phase_mean": float(r.coverage[whole].double().mean()),
            "coverage_min_in_window": float(r.coverage[window].min()),
            "uniformity_mean": float(r.uniformity[window].double().mean()),
            "pattern_score_mean": float(r.pattern_score[window].double().mean()),
            "min_separation_m": float(r.min_separation[whole].double().nan_to_num(math.inf).min()),
            "survival_mean": float(survivors.mean()),
        })
    return rows


def run_summary(run: MissionRun) -> dict[str, Any]:
    """Whole-run safety: survival (agents never collided, mean and std over trials), separation, obstacle clearance."""
    r = run.result
    agents = r.alive.shape[-1]
    survival = r.alive[-1].double().sum(-1) / agents
    summary = {
        "steps": int(r.coverage.shape[0]),
        "survival_mean": float(survival.mean()),
        "survival_std": _std(survival),
        "collisions": int(r.collisions.sum()),
        "min_separation_m": float(r.min_separation.double().nan_to_num(math.inf).min()),
        "contact_distance_m": 2 * run.agent_radius,
    }
    if run.world is not None:
        summary["min_obstacle_clearance_m"] = min_obstacle_clearance(run)
        summary["obstacles"] = run.world.count
    return summary


def min_obstacle_clearance(run: MissionRun) -> float:
    """Smallest centre distance minus obstacle radius (m) of a living agent to a true obstacle over the run."""
    assert run.world is not None
    r = run.result
    best = math.inf
    for t in range(1, r.positions.shape[0]):
        gap = run.world.clearance(r.positions[t].to(run.world.centre), t).amin(dim=-1)  # [B, N]
        living = r.alive[t - 1].to(gap.device)  # alive when the step began: a crash on this step counts
        if living.any():
            best = min(best, float(gap[living].min()))
    return best


def paper_rows() -> list[dict[str, Any]]:
    rows: list[dict[str, Any]] = [{"phase": phase, "pattern": name, "coverage_mean": cov} for phase, name, cov in PAPER_COVERAGE]
    return rows + [{"phase": "all", "survival_mean": PAPER_SURVIVAL, "steps": PAPER_STEPS}]


def _std(x: torch.Tensor) -> float:
    return float(x.std()) if x.numel() > 1 else 0.0


def sysu_markdown(rows: list[dict[str, Any]], summary: dict[str, Any], command: str, protocol: SysuProtocol, note: str) -> str:
    """The people's table: coverage per phase beside the paper's, then survival."""
    table = []
    paper_by_phase = {phase: cov for phase, _, cov in PAPER_COVERAGE}
    for row in rows:
        paper = paper_by_phase.get(row["phase"])
        table.append([
            row["phase"], row["pattern"], f"{row['first_step']}-{row['last_step']}",
            percent(row["coverage_mean"], row["coverage_std"]), percent(paper), percent(row["coverage_phase_mean"]),
            percent(row["uniformity_mean"]), percent(row["pattern_score_mean"]), number(row["min_separation_m"], 3),
        ])
    header = ["phase", "pattern", "steps", f"coverage % (final {protocol.final_steps} steps)", "coverage % (paper)",
              "coverage % (whole phase)", "uniformity %", "inside %", "min sep. (m)"]
    safety = markdown_table(
        ["", "ours", "paper"],
        [["survival %", percent(summary["survival_mean"], summary["survival_std"]), percent(PAPER_SURVIVAL)],
         ["steps", str(summary["steps"]), str(PAPER_STEPS)],
         ["collisions (all trials)", str(summary["collisions"]), "0"],
         ["min agent-agent distance (m)", number(summary["min_separation_m"], 3), "–"],
         ["min obstacle clearance (m)", number(summary.get("min_obstacle_clearance_m"), 3), "–"]],
    )
    return "\n".join([
        "# Experiment 5: S-Y-S-U mission",
        "",
        f"Command: `{command}`",
        "",
        f"Mission `{protocol.mission}`; {protocol.trials} trials (one batch; they differ by process and measurement noise), "
        f"seed {protocol.seed}. Coverage against the moving pattern at its current centre; `coverage_mean` is the mean over "
        f"each phase's final {protocol.final_steps} steps, ± the std across trials.",
        "",
        markdown_table(header, table),
        "",
        safety,
        "",
        note,
    ])


def planner_note(cfg_mapping: dict[str, Any], phase_gains: dict[str, dict[str, Any]]) -> str:
    """One line of the gains that matter here, for the Markdown (the JSON's `planner` and `phase_gains` have them
    all); phase_gains: phase name -> the gains its `planner` changes."""
    d, c, a = cfg_mapping["dynamics"], cfg_mapping["collision"], cfg_mapping["attraction"]
    collision = "none" if c == "none" else ", ".join(f"{k} {v}" for k, v in c.items())
    return (f"Planner (from the mission file): K = {cfg_mapping['samples']}, H = {cfg_mapping['horizon']}, dt = {cfg_mapping['dt']} s, "
            f"lambda = {cfg_mapping['temperature']}, energies {', '.join(cfg_mapping['energies'])}; dynamics {d}; "
            f"attraction h = {a['bandwidth']} m, r_occupy = {a['r_occupy']} m; velocity (relative to the pattern) weight "
            f"{cfg_mapping['velocity']['weight']}; collision ({collision}). Obstacles are seen through noisy fixes "
            "and a constant-velocity UKF (mean + covariance over the horizon); neighbours' shared plans are rolled "
            "forward one UKF step (eq:ukf_neighbor). "
            + "".join(f"Phase {name}: {_gains_text(gains)}. " for name, gains in phase_gains.items())
            + "Full settings: the JSON's `planner` and `phase_gains`.")


def _gains_text(gains: dict[str, Any]) -> str:
    return "; ".join(f"{section} " + ", ".join(f"{k} {v}" for k, v in values.items())
                     for section, values in gains.items())


def bench(protocol: SysuProtocol, out: Path, *, plots: bool, command: str, on_step: Callable[[int], None] | None = None) -> dict[str, Any]:
    """Run Experiment 5 and write out/sysu.json, out/sysu.md (and the PNGs) -> the JSON payload."""
    import time

    from groundstation.experiments.results import write_results

    began = time.perf_counter()
    mission, run = protocol.fly(on_step=on_step)
    rows = phase_rows(run, protocol.final_steps)
    summary = run_summary(run)
    cfg = run.cfg.to_mapping()
    gains = phase_gains(mission)
    payload: dict[str, Any] = {
        "experiment": "sysu",
        "command": command,
        "protocol": {**protocol.describe(mission, run, summary["steps"]), "final_steps": protocol.final_steps,
                     "coverage": "against the moving pattern at its current centre, elastically sized to the living agents; "
                                 "coverage_mean: mean of each phase's final final_steps steps"},
        "planner": cfg,
        "phase_gains": gains,
        "rows": rows,
        "summary": summary,
        "paper": paper_rows(),
    }
    markdown = sysu_markdown(rows, summary, command, protocol, planner_note(cfg, gains))
    if plots:
        from groundstation.experiments.mission_plots import panorama, series

        labels = [f"{r['phase']}: {100 * r['coverage_mean']:.1f} %" for r in rows]
        pictures = [
            panorama(run, mission, labels, out / "sysu_panorama.png",
                     title=f"S-Y-S-U, trial 0: trails by phase, formations at each waypoint (coverage, mean of {protocol.trials} trials)"),
            series(run, [("coverage", {"mean over trials": run.result.coverage.double().mean(1),
                                       "worst trial": run.result.coverage.double().min(1).values}, {}),
                         ("min distance (m)", {"agent-agent": run.result.min_separation.double().min(1).values},
                          {"contact 2 r": 2 * run.agent_radius})],
                   out / "sysu_series.png", run.cfg.dt),
        ]
        payload["figures"] = [str(p) for p in pictures]
        markdown += "\n\n" + "\n".join(f"![{p.stem}]({p.name})" for p in pictures)
    payload["wall_time_s"] = time.perf_counter() - began
    write_results(out, "sysu", payload, markdown)
    return payload
