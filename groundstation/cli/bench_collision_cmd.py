"""`gs bench collision` (Experiment 3) and `gs bench cvar` (Experiment 4), registered on `gs bench`.

Both batch all trials of a cell into one planner call per step; the defaults are the full
protocol of EVALUATION.md (50 trials, K = 1024); the flags shrink it for a quick look.
"""

from __future__ import annotations

import time
from pathlib import Path

import torch
import typer

from groundstation.cli.bench_cmd import _device, _names, _out, _positive, _progress, _threads
from groundstation.errors import InputError
from groundstation.experiments import collision as collision_exp
from groundstation.experiments import cvar_sweep
from groundstation.experiments.collision_scenarios import SCENARIOS
from groundstation.experiments.results import invoked_command, markdown_table, number, percent, write_results
from groundstation.output_paths import writable_dir_option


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


def _protocol(trials: int, samples: int, steps: int, cvar_samples: int, seed: int, device: str) -> collision_exp.CollisionProtocol:
    return collision_exp.CollisionProtocol(trials=_positive(trials, "--trials"), samples=_positive(samples, "--samples"),
                                           steps=_positive(steps, "--steps"), cvar_samples=_positive(cvar_samples, "--cvar-samples"),
                                           seed=seed, device=_device(device))


def _planner_note(protocol: collision_exp.CollisionProtocol, alpha: float) -> dict:
    return {m: collision_exp.planner_config(m, protocol, alpha=alpha).to_mapping() for m in collision_exp.METHODS}


def collision_markdown(rows: list[dict], command: str, protocol: collision_exp.CollisionProtocol) -> str:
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
    g = protocol.geometry
    return "\n".join([
        "# Uncertainty-aware collision avoidance (Experiment 3)",
        "",
        f"Command: `{command}`",
        "",
        f"{g.agents} agents of radius 0.2 m fly through the field towards a goal beyond x = {g.goal_x:g} m; "
        f"{protocol.trials} trials per cell, K = {protocol.samples}, H = {protocol.horizon}, dt = {protocol.dt} s, "
        f"{protocol.steps} steps, CVaR alpha = 0.9 with N_s = {protocol.cvar_samples}. Paper in brackets. "
        "Margin: mean nearest-neighbour centre distance; energy: integral of |u|^2 dt per agent (docs/collision.md).",
        "",
        markdown_table(["scenario", "method", "survival %", "margin (m)", "min sep. (m)", "util. %", "energy (J)", "path (m)"], table),
    ])


def collision(
    trials: int = typer.Option(50, help="Trials per (scenario, method), all in one batch; trial b is drawn from seed + b."),
    scenarios: str = typer.Option(",".join(SCENARIOS), help="Comma-separated scenarios (static, mixed, dynamic)."),
    methods: str = typer.Option(",".join(collision_exp.METHODS), help="Comma-separated methods (cvar, cc, baseline)."),
    samples: int = typer.Option(1024, help="K, sampled control sequences per agent and cycle."),
    steps: int = typer.Option(350, help="Steps of 0.1 s per trial (35 s: the swarm crosses the field)."),
    cvar_samples: int = typer.Option(32, help="N_s, samples of each entity's position for CVaR."),
    alpha: float = typer.Option(0.9, help="CVaR confidence level of the cvar method."),
    device: str = typer.Option("cpu", help="Torch device (cpu, cuda)."),
    seed: int = typer.Option(0, help="First trial seed; also seeds the sampler and the noise."),
    out: Path = typer.Option(Path("results"), help="Directory for collision.json and collision.md.",
                             callback=writable_dir_option),
    threads: int | None = typer.Option(None, help="Torch CPU threads (default: torch's choice)."),
) -> None:
    """Experiment 3: CVaR-MPPI vs CC-MPPI vs Baseline in static, mixed and dynamic fields (paper Table "Comprehensive Performance")."""
    _threads(threads)
    scens = _names(scenarios, tuple(SCENARIOS), "--scenarios")
    meths = _names(methods, collision_exp.METHODS, "--methods")
    (alpha,) = _floats(str(alpha), "--alpha", low=0.0, high=1.0)
    protocol = _protocol(trials, samples, steps, cvar_samples, seed, device)
    began = time.perf_counter()
    with _progress() as progress:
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
    json_path, md_path = write_results(out, "collision", payload, collision_markdown(rows, command, protocol))
    for r in rows:
        _out.print(f"{r['scenario']}/{r['method']}: survival {percent(r['survival_mean'], r['survival_std'])} %")
    _out.print(f"wrote {json_path} and {md_path}")


def cvar(
    trials: int = typer.Option(50, help="Trials per (alpha, obstacles) cell, all in one batch."),
    alphas: str = typer.Option(",".join(f"{a:g}" for a in cvar_sweep.ALPHAS), help="Comma-separated CVaR confidence levels."),
    obstacles: str = typer.Option(",".join(map(str, cvar_sweep.OBSTACLES)), help="Comma-separated dynamic obstacle counts."),
    samples: int = typer.Option(1024, help="K, sampled control sequences per agent and cycle."),
    steps: int = typer.Option(350, help="Steps of 0.1 s per trial (35 s: the swarm crosses the field)."),
    cvar_samples: int = typer.Option(32, help="N_s, samples of each entity's position for CVaR."),
    device: str = typer.Option("cpu", help="Torch device (cpu, cuda)."),
    seed: int = typer.Option(0, help="First trial seed; also seeds the sampler and the noise."),
    out: Path = typer.Option(Path("results"), help="Directory for cvar.json, cvar.md and the heat-map PNGs.",
                             callback=writable_dir_option),
    plots: bool = typer.Option(True, help="Write the heat maps."),
    threads: int | None = typer.Option(None, help="Torch CPU threads (default: torch's choice)."),
) -> None:
    """Experiment 4: CVaR alpha x dynamic obstacle count (paper Table "The Impact of alpha" and its heat maps)."""
    _threads(threads)
    alpha_list = _floats(alphas, "--alphas", low=0.0, high=1.0)
    counts = _ints(obstacles, "--obstacles")
    protocol = _protocol(trials, samples, steps, cvar_samples, seed, device)
    began = time.perf_counter()
    with _progress() as progress:
        task = progress.add_task("cvar", total=len(alpha_list) * len(counts) * protocol.steps)
        rows = cvar_sweep.run_sweep(protocol, alpha_list, counts,
                                    on_step=lambda label, t: progress.update(task, advance=1, description=f"cvar {label}"))
    table = cvar_sweep.composite_table(rows)
    command = invoked_command()
    payload = {
        "experiment": "cvar", "command": command,
        "protocol": {**protocol.describe(), "device": protocol.device, "threads": torch.get_num_threads(),
                     "alphas": alpha_list, "dynamic_obstacles": counts},
        "planner": collision_exp.planner_config("cvar", protocol, alpha=alpha_list[0]).to_mapping(),
        "rows": rows, "alpha_table": table, "paper": cvar_sweep.PAPER_ALPHA, "wall_time_s": time.perf_counter() - began,
    }
    markdown = cvar_sweep.sweep_markdown(rows, table, command, protocol)
    if plots:
        pictures = cvar_sweep.heat_maps(rows, out)
        payload["figures"] = [str(p) for p in pictures]
        markdown += "\n\n" + "\n".join(f"![{p.stem}]({p.name})" for p in pictures)
    json_path, md_path = write_results(out, "cvar", payload, markdown)
    best = max(table, key=lambda t: t["composite_70_30"])
    _out.print(f"best composite (70:30): alpha {best['alpha']:g} ({best['composite_70_30']:.3f})")
    _out.print(f"wrote {json_path} and {md_path}")
