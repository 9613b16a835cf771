"""`gs bench collision` (Experiment 3) and `gs bench cvar` (Experiment 4), registered on `gs bench`.

Both batch all trials of a cell into one planner call per step; the defaults are the full
protocol of EVALUATION.md (50 trials, K = 1024); the flags shrink it for a quick look.
"""

from __future__ import annotations

import time
from pathlib import Path
from typing import Annotated

import torch
import typer

from groundstation.cli.bench_options import (DeviceOpt, OutOpt, PlotsOpt, SamplesOpt, ThreadsOpt, console, names,
                                             positive, progress_bar, seed_option, use_threads)
from groundstation.errors import InputError
from groundstation.experiments import collision as collision_exp
from groundstation.experiments import cvar_sweep, pooling
from groundstation.experiments.collision_scenarios import SCENARIOS
from groundstation.experiments.results import invoked_command, markdown_table, number, percent, write_results


# both fly the collision field (groundstation.experiments.collision): the same flags mean the same
StepsOpt = Annotated[int, typer.Option(help="Steps of 0.1 s per trial (35 s: the swarm crosses the field).")]
CvarSamplesOpt = Annotated[int, typer.Option(help="N_s, samples of each entity's position for CVaR.")]
SeedOpt = Annotated[int, seed_option("First trial seed; also seeds the sampler and the noise.")]


def _floats(value: str, flag: str, *, low: float, high: float) -> list[float]:
    try:
        values = [float(v) for v in value.split(",") if v.strip()]
    except ValueError:
        raise InputError(f"expected comma-separated numbers, found {value!r}", where=flag) from None
    if not values or any(not low < v < high for v in values):
        raise InputError(f"expected numbers in ({low:g}, {high:g}), found {value!r}", where=flag)
    return values


def _ints(value: str, flag: str) -> list[int]:
    try:
        values = [int(v) for v in value.split(",") if v.strip()]
    except ValueError:
        raise InputError(f"expected comma-separated whole numbers, found {value!r}", where=flag) from None
    if not values or any(v <= 0 for v in values):
        raise InputError(f"expected positive whole numbers, found {value!r}", where=flag)
    return values


def _protocol(trials: int, samples: int, steps: int, cvar_samples: int, seed: int,
              device: str) -> collision_exp.CollisionProtocol:
    return collision_exp.CollisionProtocol(trials=positive(trials, "--trials"), samples=positive(samples, "--samples"),
                                           steps=positive(steps, "--steps"),
                                           cvar_samples=positive(cvar_samples, "--cvar-samples"), seed=seed, device=device)


def _planner_note(protocol: collision_exp.CollisionProtocol, alpha: float) -> dict:
    return {m: collision_exp.planner_config(m, protocol, alpha=alpha).to_mapping() for m in collision_exp.METHODS}


def collision_markdown(rows: list[dict], command: str, protocol: dict) -> str:
    """protocol: the results file's record (CollisionProtocol.describe)."""
    paper = {(p["scenario"], p["method"]): p for p in collision_exp.PAPER_COLLISION}
    table = []
    for r in rows:
        p = paper.get((r["scenario"], r["method"]), {})
        table.append([
            r["scenario"], r["method"],
            f"{percent(r['survival_mean'], r['survival_std'])} ({percent(p.get('survival_mean'), p.get('survival_std'))})",
            f"{number(r['margin_m'])} ({number(p.get('margin_m'))})",
            number(r["min_separation_m"]),
            f"{percent(r['utilisation'])} ({percent(p.get('utilisation'))})",
            f"{number(r['energy_j'], 1)} ({number(p.get('energy_j'), 1)})",
            f"{number(r['path_m'], 1)} ({number(p.get('path_m'), 1)})",
        ])
    return "\n".join([
        "# Uncertainty-aware collision avoidance (Experiment 3)",
        "",
        f"Command: `{command}`",
        "",
        f"{protocol['agents']} agents of radius 0.2 m fly through the field towards a goal beyond x = "
        f"{protocol['goal_x_m']:g} m; {protocol['trials']} trials per cell, K = {protocol['samples']}, "
        f"H = {protocol['horizon']}, dt = {protocol['dt']} s, {protocol['steps']} steps, CVaR alpha = "
        f"{protocol['alpha']:g} with N_s = {protocol['cvar_samples']}. Paper in brackets. "
        "Margin: mean nearest-neighbour centre distance; energy: integral of |u|^2 dt per agent (docs/collision.md).",
        "",
        markdown_table(["scenario", "method", "survival %", "margin (m)", "min sep. (m)", "util. %", "energy (J)", "path (m)"], table),
    ])


def collision(
    trials: Annotated[int, typer.Option(
        help="Trials per (scenario, method), all in one batch; trial b is drawn from seed + b.")] = 50,
    scenarios: Annotated[str, typer.Option(
        help="Comma-separated scenarios (static, mixed, dynamic).")] = ",".join(SCENARIOS),
    methods: Annotated[str, typer.Option(
        help="Comma-separated methods (cvar, cc, baseline).")] = ",".join(collision_exp.METHODS),
    samples: SamplesOpt = 1024,
    steps: StepsOpt = 350,
    cvar_samples: CvarSamplesOpt = 32,
    alpha: Annotated[float, typer.Option(help="CVaR confidence level of the cvar method.")] = 0.9,
    device: DeviceOpt = "cpu",
    seed: SeedOpt = 0,
    out: OutOpt = Path("results"),
    threads: ThreadsOpt = None,
) -> None:
    """Experiment 3: CVaR-MPPI vs CC-MPPI vs Baseline in static, mixed and dynamic fields (paper Table "Comprehensive Performance")."""
    use_threads(threads)
    scens = names(scenarios, tuple(SCENARIOS), "--scenarios")
    meths = names(methods, collision_exp.METHODS, "--methods")
    (alpha,) = _floats(str(alpha), "--alpha", low=0.0, high=1.0)
    protocol = _protocol(trials, samples, steps, cvar_samples, seed, device)
    began = time.perf_counter()
    with progress_bar() as progress:
        task = progress.add_task("collision", total=len(scens) * len(meths) * protocol.steps)
        rows = collision_exp.run_collision(protocol, scens, meths, alpha=alpha,
                                           on_step=lambda label, t: progress.update(task, advance=1, description=f"collision {label}"))
    command = invoked_command()
    payload = {
        "experiment": "collision", "command": command,
        "protocol": {**protocol.describe(), "device": protocol.device, "threads": torch.get_num_threads(), "alpha": alpha},
        "planner": _planner_note(protocol, alpha), "rows": rows,
        "paper": [p for p in collision_exp.PAPER_COLLISION if p["scenario"] in scens and p["method"] in meths],
        "wall_time_s": time.perf_counter() - began,
    }
    _write_collision(payload, out)


def _write_collision(payload: dict, out: Path, notes: str = "") -> None:
    """DIR/collision.json and .md of a run's (or a pool's) payload, and the survival of each cell."""
    rows = payload["rows"]
    markdown = collision_markdown(rows, payload["command"], payload["protocol"]) + notes
    json_path, md_path = write_results(out, "collision", payload, markdown)
    for r in rows:
        console.print(f"{r['scenario']}/{r['method']}: survival {percent(r['survival_mean'], r['survival_std'])} %")
    console.print(f"wrote {json_path} and {md_path}")


def cvar(
    trials: Annotated[int, typer.Option(help="Trials per (alpha, obstacles) cell, all in one batch.")] = 50,
    alphas: Annotated[str, typer.Option(
        help="Comma-separated CVaR confidence levels.")] = ",".join(f"{a:g}" for a in cvar_sweep.ALPHAS),
    obstacles: Annotated[str, typer.Option(
        help="Comma-separated dynamic obstacle counts.")] = ",".join(map(str, cvar_sweep.OBSTACLES)),
    samples: SamplesOpt = 1024,
    steps: StepsOpt = 350,
    cvar_samples: CvarSamplesOpt = 32,
    device: DeviceOpt = "cpu",
    seed: SeedOpt = 0,
    out: OutOpt = Path("results"),
    plots: PlotsOpt = True,
    threads: ThreadsOpt = None,
) -> None:
    """Experiment 4: CVaR alpha x dynamic obstacle count (paper Table "The Impact of alpha" and its heat maps)."""
    use_threads(threads)
    alpha_list = _floats(alphas, "--alphas", low=0.0, high=1.0)
    counts = _ints(obstacles, "--obstacles")
    protocol = _protocol(trials, samples, steps, cvar_samples, seed, device)
    began = time.perf_counter()
    with progress_bar() as progress:
        task = progress.add_task("cvar", total=len(alpha_list) * len(counts) * protocol.steps)
        rows = cvar_sweep.run_sweep(protocol, alpha_list, counts,
                                    on_step=lambda label, t: progress.update(task, advance=1, description=f"cvar {label}"))
    command = invoked_command()
    payload = {
        "experiment": "cvar", "command": command,
        "protocol": {**protocol.describe(), "device": protocol.device, "threads": torch.get_num_threads(),
                     "alphas": alpha_list, "dynamic_obstacles": counts},
        "planner": collision_exp.planner_config("cvar", protocol, alpha=alpha_list[0]).to_mapping(),
        "rows": rows, "paper": cvar_sweep.PAPER_ALPHA, "wall_time_s": time.perf_counter() - began,
    }
    _write_cvar(payload, out, plots)


def _write_cvar(payload: dict, out: Path, plots: bool, notes: str = "") -> None:
    """DIR/cvar.json and .md (and the heat maps) of a run's (or a pool's) payload, its alpha table added."""
    rows = payload["rows"]
    table = cvar_sweep.composite_table(rows)
    payload = {**payload, "alpha_table": table}
    markdown = cvar_sweep.sweep_markdown(rows, table, payload["command"], payload["protocol"]) + notes
    if plots:
        pictures = cvar_sweep.heat_maps(rows, out)
        payload["figures"] = [str(p) for p in pictures]
        markdown += "\n\n" + "\n".join(f"![{p.stem}]({p.name})" for p in pictures)
    json_path, md_path = write_results(out, "cvar", payload, markdown)
    best = max(table, key=lambda t: t["composite_70_30"])
    console.print(f"best composite (70:30): alpha {best['alpha']:g} ({best['composite_70_30']:.3f})")
    console.print(f"wrote {json_path} and {md_path}")


def pool(
    results: Annotated[list[Path], typer.Argument(
        metavar="RESULTS", help="Results files (DIR/collision.json or DIR/cvar.json) of runs at other seeds.")],
    out: OutOpt = Path("results"),
    plots: PlotsOpt = True,
) -> None:
    """Pool runs of gs bench collision or cvar that flew disjoint trials (--seed S --trials T) into one table."""
    runs = [(path, pooling.read_results(path)) for path in results]
    payload = {**pooling.pool(runs), "command": invoked_command()}
    notes = pooling.pooled_markdown(payload)
    if payload["experiment"] == "cvar":
        _write_cvar(payload, out, plots, notes)
    else:
        _write_collision(payload, out, notes)
