"""`gs bench formation` (Experiment 1) and `gs bench healing` (Experiment 2), registered on `gs bench`: 30 agents
form the library's patterns in the batch simulator, and re-cover the A after losing some of them."""

from __future__ import annotations

import time
from pathlib import Path
from typing import Annotated, Optional

import torch
import typer

from groundstation.cli.bench_options import (DeviceOpt, OutOpt, PlotsOpt, SamplesOpt, ThreadsOpt, console, names,
                                             positive, progress_bar, seed_option, use_threads)
from groundstation.errors import InputError
from groundstation.experiments import formation as formation_exp
from groundstation.experiments import healing as healing_exp
from groundstation.experiments.results import invoked_command, write_results

MethodsOpt = Annotated[str, typer.Option(help="Comma-separated methods.")]


def _planner_record(methods: list[str], protocol: formation_exp.FormationProtocol) -> tuple[dict, dict]:
    """The JSON's `planner` (the settings every method shares, its energies left out) and each method's energies."""
    cfg = formation_exp.method_config(methods[0], protocol).to_mapping()
    cfg.pop("energies")
    return cfg, {m: list(formation_exp.METHOD_ENERGIES[m]) for m in methods}


def _gains_note(cfg_mapping: dict) -> str:
    a, r, b, c = cfg_mapping["attraction"], cfg_mapping["repulsion"], cfg_mapping["boundary"], cfg_mapping["collision"]
    d = cfg_mapping["dynamics"]
    return (
        f"Planner (same for every pattern; methods differ only in the density term): K = {cfg_mapping['samples']}, "
        f"H = {cfg_mapping['horizon']}, dt = {cfg_mapping['dt']} s, lambda = {cfg_mapping['temperature']}, "
        f"Sigma_U^(1/2) = {cfg_mapping['noise_std']} m/s^2; "
        f"|v| <= {d['max_speed']} m/s, |a| <= {d['max_accel']} m/s^2; "
        f"boundary w_b = {b['weight']}, kappa_b = {b['kappa']}, lambda_b = {b['linear']}, eps = {b['margin']} m; "
        f"attraction gamma_a = {a['gain']}, h = {a['bandwidth']} m, r_occupy = {a['r_occupy']} m, "
        f"grid {a['grid_spacing']} m ({a['method']}); "
        f"repulsion gamma_r = {r['gain']}, h = {r['bandwidth']} m; "
        f"control effort {cfg_mapping['control_effort']['weight']}; "
        f"velocity (hover) {cfg_mapping['velocity']['weight']} per (m/s)^2; "
        f"collision ({c['potential']}) gain {c['gain']}, margin {c['margin']} m, crash penalty {c['crash_penalty']}; "
        f"neighbours: nearest {cfg_mapping['max_neighbours']} within {cfg_mapping['sensing_radius']} m. "
        "Full settings: the JSON's `planner`."
    )


def formation(
    trials: Annotated[int, typer.Option(help="Trials per (pattern, method); trial b starts from seed + b.")] = 10,
    patterns: Annotated[str, typer.Option(help="Comma-separated patterns.")] = ",".join(formation_exp.PATTERNS),
    methods: MethodsOpt = ",".join(formation_exp.METHODS),
    samples: SamplesOpt = 1024,
    steps: Annotated[int, typer.Option(help="Steps of 0.1 s per trial.")] = 100,
    device: DeviceOpt = "cpu",
    seed: Annotated[int, seed_option("First trial seed; also seeds the sampler and the process noise.")] = 0,
    out: OutOpt = Path("results"),
    plots: PlotsOpt = True,
    threads: ThreadsOpt = None,
    hover: Annotated[Optional[float], typer.Option(
        help="Override the hover (velocity) weight of every method (sensitivity runs).")] = None,
) -> None:
    """Experiment 1: 30 agents form circle, square, star, A and 8 (paper Table "Density Field Formation Control")."""
    use_threads(threads)
    pats = names(patterns, formation_exp.PATTERNS, "--patterns")
    meths = names(methods, formation_exp.METHODS, "--methods")
    if hover is not None and not hover >= 0:
        raise InputError(f"expected a number >= 0, found {hover}", where="--hover")
    protocol = formation_exp.FormationProtocol(trials=positive(trials, "--trials"), steps=positive(steps, "--steps"),
                                               samples=positive(samples, "--samples"), seed=seed, device=device,
                                               hover_weight=hover)
    began = time.perf_counter()
    with progress_bar() as progress:
        task = progress.add_task("formation", total=len(pats) * len(meths) * protocol.steps)

        def tick(pattern: str, method: str, t: int) -> None:
            progress.update(task, advance=1, description=f"formation {pattern}/{method}")

        rows, runs = formation_exp.run_formation(protocol, pats, meths, on_step=tick)
    cfg, energies = _planner_record(meths, protocol)
    command = invoked_command()
    payload = {
        "experiment": "formation",
        "command": command,
        "protocol": {"agents": protocol.agents, "trials": protocol.trials, "steps": protocol.steps,
                     "samples": protocol.samples, "horizon": protocol.horizon, "seed": protocol.seed, "dt": 0.1,
                     "workspace_m": protocol.workspace,
                     "min_start_distance_m": protocol.min_start_distance, "area_per_agent_m2": protocol.area_per_agent,
                     "final_steps": protocol.final_steps, "process_noise_std": protocol.process_noise_std,
                     "device": protocol.device, "threads": torch.get_num_threads(),
                     "method_energies": energies},
        "planner": cfg,
        "rows": rows,
        "paper": formation_exp.paper_rows(pats, meths),
        "wall_time_s": time.perf_counter() - began,
    }
    markdown = formation_exp.formation_markdown(rows, command, protocol, _gains_note(cfg))
    if plots:
        from groundstation.experiments.plots import coverage_overview, formation_figure, formation_overview

        shapes = {p: formation_exp.centred_pattern(p, protocol.agents, protocol.area_per_agent) for p in pats}
        pictures = [formation_figure(runs[(p, m)], shapes[p], 0, f"{p} / {m}", out / f"formation_{p}_{m}.png")
                    for p in pats for m in meths]
        pictures.append(formation_overview(runs, shapes, meths, 0, out / "formation_overview.png"))
        pictures.append(coverage_overview(runs, pats, meths, out / "formation_coverage.png"))
        payload["figures"] = [str(p) for p in pictures]
        markdown += "\n\n" + "\n".join(f"![{p.stem}]({p.name})" for p in pictures[-2:])
    json_path, md_path = write_results(out, "formation", payload, markdown)
    console.print(f"wrote {json_path} and {md_path}")


def healing(
    trials: Annotated[int, typer.Option(help="Trials per (loss, method).")] = 10,
    methods: MethodsOpt = ",".join(formation_exp.METHODS),
    samples: SamplesOpt = 1024,
    steps: Annotated[int, typer.Option(help="Steps in all (the loss happens before --loss-step).")] = 120,
    loss_step: Annotated[int, typer.Option(
        help="Agents are removed before this step (needs >= 5 steps before it).")] = 60,
    device: DeviceOpt = "cpu",
    seed: Annotated[int, seed_option("First trial seed; also seeds the sampler, process noise and removals.")] = 0,
    out: OutOpt = Path("results"),
    plots: PlotsOpt = True,
    threads: ThreadsOpt = None,
) -> None:
    """Experiment 2: A pattern, 10/20/50 % of the agents removed at step 60 (paper Table "Formation Self-Healing")."""
    use_threads(threads)
    meths = names(methods, formation_exp.METHODS, "--methods")
    if loss_step < 5:
        raise InputError(f"expected at least 5 (the pre-loss window is the 5 steps before it), found {loss_step}",
                         where="--loss-step")
    if steps <= loss_step:
        raise InputError(f"expected more steps than --loss-step ({loss_step}), found {steps}", where="--steps")
    f = formation_exp.FormationProtocol(trials=positive(trials, "--trials"), steps=steps,
                                        samples=positive(samples, "--samples"), seed=seed, device=device)
    protocol = healing_exp.HealingProtocol(formation=f, loss_step=loss_step, pre_window=(loss_step - 5, loss_step))
    began = time.perf_counter()
    with progress_bar() as progress:
        task = progress.add_task("healing", total=len(meths) * steps)
        rows, runs = healing_exp.run_healing(
            protocol, meths, on_step=lambda m, t: progress.update(task, advance=1, description=f"healing {m}"))
    cfg, energies = _planner_record(meths, f)
    command = invoked_command()
    payload = {
        "experiment": "healing",
        "command": command,
        "protocol": {"agents": f.agents, "trials": f.trials, "steps": steps, "samples": f.samples, "horizon": f.horizon,
                     "seed": seed, "dt": 0.1, "pattern": protocol.pattern, "loss_step": loss_step,
                     "pre_window": list(protocol.pre_window), "final_steps": f.final_steps,
                     "losses": list(protocol.losses), "process_noise_std": f.process_noise_std, "device": f.device,
                     "threads": torch.get_num_threads(),
                     "method_energies": energies},
        "planner": cfg,
        "rows": rows,
        "paper": healing_exp.paper_rows(meths, protocol.losses),
        "wall_time_s": time.perf_counter() - began,
    }
    markdown = healing_exp.healing_markdown(rows, command, protocol, _gains_note(cfg))
    if plots:
        from groundstation.experiments.plots import healing_figure

        shape = formation_exp.centred_pattern(protocol.pattern, f.agents, f.area_per_agent)
        pictures = [healing_figure(runs[m], shape, protocol.losses, f.trials, loss_step, m, out / f"healing_{m}.png")
                    for m in meths]
        payload["figures"] = [str(p) for p in pictures]
        markdown += "\n\n" + "\n".join(f"![{p.stem}]({p.name})" for p in pictures)
    json_path, md_path = write_results(out, "healing", payload, markdown)
    console.print(f"wrote {json_path} and {md_path}")
