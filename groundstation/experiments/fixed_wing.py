"""Experiment 6: fixed-wing generalisation (paper "Generalization to Fixed-Wing UAVs").

8 fixed-wing agents fly the seven phases of mission_files/fixed_wing.yaml (V formation, V to line,
a 12 m channel, straight flight, U-turn, a field of moving obstacles, return) as moving patterns.
The planner is unchanged: the robot type's `vehicle: fixed_wing` makes it roll out the unicycle
model (groundstation.planner.dynamics.unicycle), whose limits hold for any control.

Every number below is read from the logged true states (SimResult.states, [T+1, B, N, 4]):
- spacing: centre distances between living agents; `min_spacing_m` the smallest over the phase,
  `mean_spacing_m` the mean nearest-neighbour distance (over agents, steps and trials);
- collisions: agent pairs closer than 2 r_agent (the robot type's radius) after a step;
  `near_misses`: pair episodes that come within the 3.0 m safety distance (planner margin);
- speed (state's speed) and turn rate (heading change per step / dt) of every living agent at
  every step. check_limits() raises if any step broke the stall or turn-rate limit.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import torch
from torch import Tensor

from groundstation.experiments.mission_sim import MissionProtocol, MissionRun, phase_gains
from groundstation.experiments.results import markdown_table, number
from groundstation.metrics import composite
from groundstation.mission import Mission
from groundstation.planner.dynamics.unicycle import Unicycle

DEFAULT_MISSION = Path("mission_files/fixed_wing.yaml")
SAFETY_DISTANCE_M = 3.0  # EVALUATION.md Experiment 6

# paper, Generalization to Fixed-Wing UAVs (whole mission, 420 steps)
PAPER: dict[str, Any] = {"phase": "all", "mean_spacing_m": 6.90, "min_spacing_m": 1.40, "collisions": 0, "near_misses": 2,
                         "mean_speed_mps": 9.78, "min_speed_limit_mps": 1.5, "max_turn_rate_limit_radps": 0.5,
                         "formation_score": 0.403, "inside_ratio": 0.304, "steps": 420}


@dataclass(frozen=True)
class FixedWingProtocol(MissionProtocol):
    mission: Path = DEFAULT_MISSION
    process_noise_std: float = 0.05  # on both channels: m/s^2 and rad/s (clamped by the model afterwards)
    tracker_acceleration_std: float = 1.0  # m/s^2: the crossers turn round at A omega^2 = 1.1 m/s^2


def run_fixed_wing(protocol: FixedWingProtocol, *, on_step: Callable[[int], None] | None = None) -> tuple[Mission, MissionRun]:
    """The mission flown, refused unless its robots fly the unicycle model."""
    mission, run = protocol.fly(on_step=on_step)
    if not isinstance(run.cfg.dynamics, Unicycle):
        raise ValueError(f"{protocol.mission}: expected fixed-wing robots (unicycle dynamics), found {type(run.cfg.dynamics).__name__}")
    return mission, run


@dataclass(frozen=True)
class FlightLog:
    """Per-step quantities of the living agents, from the logged states. T steps, B trials, N agents.

    speed [T, B, N] m/s after each step; turn [T, B, N] rad/s over each step; living [T, B, N] bool
    (alive when the step began: a step that ends in a crash is still checked); distance [T, B, N, N] m
    between agents after each step (inf on the diagonal and for pairs not both living).
    """

    speed: Tensor
    turn: Tensor
    living: Tensor
    distance: Tensor

    @staticmethod
    def of(run: MissionRun) -> FlightLog:
        r = run.result
        states = r.states.double()
        living = r.alive[:-1]
        dtheta = torch.remainder(states[1:, ..., 2] - states[:-1, ..., 2] + math.pi, 2 * math.pi) - math.pi
        pos = r.positions[1:].double()
        n = pos.shape[-2]
        blocked = torch.eye(n, dtype=torch.bool) | ~living.unsqueeze(-1) | ~living.unsqueeze(-2)
        distance = torch.cdist(pos, pos).masked_fill(blocked, math.inf)
        return FlightLog(speed=states[1:, ..., 3], turn=dtheta.abs() / run.cfg.dt, living=living, distance=distance)


def check_limits(log: FlightLog, dynamics: Unicycle, tolerance: float = 1e-4) -> None:
    """Raise AssertionError naming the worst step if a living agent flew below the stall speed or turned too fast."""
    speed = log.speed.masked_fill(~log.living, math.inf)
    turn = log.turn.masked_fill(~log.living, 0.0)
    if float(speed.min()) < dynamics.min_speed - tolerance:
        t, b, i = _where(speed == speed.min())
        raise AssertionError(f"trial {b} agent {i} flew at {float(speed.min()):.4f} m/s at step {t}, below {dynamics.min_speed} m/s")
    if float(turn.max()) > dynamics.max_turn_rate + tolerance:
        t, b, i = _where(turn == turn.max())
        raise AssertionError(f"trial {b} agent {i} turned at {float(turn.max()):.4f} rad/s at step {t}, above {dynamics.max_turn_rate} rad/s")


def _where(mask: Tensor) -> tuple[int, ...]:
    return tuple(int(v) for v in mask.nonzero()[0])


def _pair_episodes(close: Tensor) -> int:
    """Times a pair enters `close` ([T, B, N, N] bool, symmetric): rising edges over time, each pair once."""
    entered = close[1:] & ~close[:-1]
    return int((close[0].sum() + entered.sum()) // 2)


def _segment(log: FlightLog, first: int, last: int, contact: float, safety: float) -> dict[str, Any]:
    sl = slice(first, last + 1)
    living, d = log.living[sl], log.distance[sl]
    nearest = d.min(dim=-1).values
    ok = living & torch.isfinite(nearest)
    speed = log.speed[sl][living]
    return {
        "min_spacing_m": float(d.min()),
        "mean_spacing_m": float(nearest[ok].mean()) if ok.any() else math.nan,
        "collisions": _pair_episodes(d < contact),
        "near_misses": _pair_episodes(d < safety),
        "min_speed_mps": float(speed.min()),
        "mean_speed_mps": float(speed.mean()),
        "max_speed_mps": float(speed.max()),
        "max_turn_rate_radps": float(log.turn[sl][living].max()),
    }


def fixed_wing_rows(run: MissionRun, log: FlightLog) -> list[dict[str, Any]]:
    """One row per phase and one for the whole mission ("all"); formation quality from the batch sim's metrics."""
    r = run.result
    contact = 2 * run.agent_radius
    spans = [(s.name, s.pattern_name, s.first, s.last) for s in run.schedule.spans]
    rows = []
    for name, pattern, first, last in spans + [("all", "-", 0, run.schedule.steps - 1)]:
        sl = slice(first, last + 1)
        score = composite(r.pattern_score[sl].double(), r.uniformity[sl].double(), r.coverage[sl].double())
        rows.append({
            "phase": name, "pattern": pattern, "first_step": first, "last_step": last, "trials": int(r.alive.shape[1]),
            **_segment(log, first, last, contact, SAFETY_DISTANCE_M),
            "inside_ratio": float(r.pattern_score[sl].double().nanmean()),
            "coverage_mean": float(r.coverage[sl].double().nanmean()),
            "formation_score": float(score.nanmean()),
        })
    return rows


def run_summary(run: MissionRun, rows: list[dict[str, Any]]) -> dict[str, Any]:
    """Whole-mission safety: collisions with each other and with obstacles, survival, limits."""
    r = run.result
    total = rows[-1]
    removed = int(r.collisions.sum())
    summary = {
        "steps": run.schedule.steps,
        "inter_agent_collisions": total["collisions"],
        "obstacle_crashes": removed - 2 * total["collisions"],
        "survival_mean": float((r.alive[-1].double().sum(-1) / r.alive.shape[-1]).mean()),
        "contact_distance_m": 2 * run.agent_radius,
        "safety_distance_m": SAFETY_DISTANCE_M,
        "limits": {"min_speed_mps": run.cfg.dynamics.min_speed, "max_turn_rate_radps": run.cfg.dynamics.max_turn_rate},
    }
    if run.world is not None:
        from groundstation.experiments.sysu import min_obstacle_clearance

        summary["min_obstacle_clearance_m"] = min_obstacle_clearance(run)
    return summary


def fixed_wing_markdown(rows: list[dict[str, Any]], summary: dict[str, Any], command: str, protocol: FixedWingProtocol, note: str) -> str:
    table = [[
        r["phase"], r["pattern"], f"{r['first_step']}-{r['last_step']}", number(r["min_spacing_m"]), number(r["mean_spacing_m"]),
        str(r["collisions"]), str(r["near_misses"]), number(r["min_speed_mps"]), number(r["mean_speed_mps"]),
        number(r["max_turn_rate_radps"], 3), number(r["inside_ratio"], 3), number(r["formation_score"], 3),
    ] for r in rows]
    p = PAPER
    table.append(["all (paper)", "", f"0-{p['steps'] - 1}", number(p["min_spacing_m"]), number(p["mean_spacing_m"]), str(p["collisions"]),
                  str(p["near_misses"]), "≥ 1.5", number(p["mean_speed_mps"]), "≤ 0.5", number(p["inside_ratio"], 3),
                  number(p["formation_score"], 3)])
    header = ["phase", "pattern", "steps", "min spacing (m)", "mean NN spacing (m)", "collisions", "near misses (< 3 m)",
              "min speed (m/s)", "mean speed (m/s)", "max turn rate (rad/s)", "inside ratio", "formation score"]
    return "\n".join([
        "# Experiment 6: fixed-wing generalisation",
        "",
        f"Command: `{command}`",
        "",
        f"Mission `{protocol.mission}`; {protocol.trials} trials (one batch), seed {protocol.seed}. Limits: speed ≥ "
        f"{summary['limits']['min_speed_mps']} m/s, turn rate ≤ {summary['limits']['max_turn_rate_radps']} rad/s, checked at every "
        f"step of every living agent from the logged states (the bench fails otherwise). A collision is two centres closer "
        f"than {summary['contact_distance_m']:g} m; near misses count pair episodes within the {SAFETY_DISTANCE_M:g} m safety distance.",
        "",
        markdown_table(header, table),
        "",
        f"Inter-agent collisions: {summary['inter_agent_collisions']}; obstacle crashes: {summary['obstacle_crashes']}; "
        f"survival {100 * summary['survival_mean']:.1f} %; closest approach to an obstacle "
        f"{number(summary.get('min_obstacle_clearance_m'))} m (centre distance minus obstacle radius).",
        "",
        note,
    ])


def bench(protocol: FixedWingProtocol, out: Path, *, plots: bool, command: str, on_step: Callable[[int], None] | None = None) -> dict[str, Any]:
    """Run Experiment 6, check the limits from the logged states, write out/fixedwing.json and .md (and PNGs)."""
    import time

    from groundstation.experiments.results import write_results
    from groundstation.experiments.sysu import planner_note

    began = time.perf_counter()
    mission, run = run_fixed_wing(protocol, on_step=on_step)
    log = FlightLog.of(run)
    check_limits(log, run.cfg.dynamics)
    rows = fixed_wing_rows(run, log)
    summary = run_summary(run, rows)
    cfg = run.cfg.to_mapping()
    gains = phase_gains(mission)
    payload: dict[str, Any] = {
        "experiment": "fixedwing",
        "command": command,
        "protocol": {**protocol.describe(mission, run, summary["steps"]),
                     "mean_spacing": "mean over living agents, steps and trials of the nearest-neighbour centre distance"},
        "planner": cfg,
        "phase_gains": gains,
        "rows": rows,
        "summary": summary,
        "limits_checked": True,
        "paper": [PAPER],
    }
    markdown = fixed_wing_markdown(rows, summary, command, protocol, planner_note(cfg, gains))
    if plots:
        from groundstation.experiments.mission_plots import panorama, phase_closeups, series

        labels = [f"{s.name}" for s in run.schedule.spans]
        nearest = log.distance.min(dim=-1).values  # [T, B, N]
        finite = torch.isfinite(nearest)
        speed = log.speed.masked_fill(~log.living, float("nan"))
        pictures = [
            panorama(run, mission, labels, out / "fixed_wing_panorama.png", dot_size=8.0, inches_per_metre=0.07,
                     title="Fixed-wing mission, trial 0: trails by phase and the formation at the end of each phase"),
            phase_closeups(run, mission, labels, out / "fixed_wing_phases.png"),
            series(run, [
                ("speed (m/s)", {"min": speed.flatten(1).nan_to_num(1e9).min(1).values,
                                 "mean": speed.flatten(1).nanmean(1),
                                 "max": speed.flatten(1).nan_to_num(-1e9).max(1).values}, {"stall 1.5 m/s": run.cfg.dynamics.min_speed}),
                ("|turn rate| (rad/s)", {"max over agents": log.turn.masked_fill(~log.living, 0.0).flatten(1).max(1).values},
                 {"limit 0.5 rad/s": run.cfg.dynamics.max_turn_rate}),
                ("spacing (m)", {"min": log.distance.flatten(1).min(1).values,
                                 "mean nearest neighbour": torch.where(finite, nearest, 0.0).flatten(1).sum(1) / finite.flatten(1).sum(1)},
                 {"safety 3 m": SAFETY_DISTANCE_M, "contact": 2 * run.agent_radius}),
            ], out / "fixed_wing_series.png", run.cfg.dt),
        ]
        payload["figures"] = [str(p) for p in pictures]
        markdown += "\n\n" + "\n".join(f"![{p.stem}]({p.name})" for p in pictures)
    payload["wall_time_s"] = time.perf_counter() - began
    write_results(out, "fixedwing", payload, markdown)
    return payload
