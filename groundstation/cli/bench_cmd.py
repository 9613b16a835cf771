"""`gs bench ...`: the benchmarks that reproduce the paper's tables (EVALUATION.md).

Each writes DIR/NAME.json and DIR/NAME.md (default DIR: results/) and says where.
The full protocol is the default; the flags shrink it for a quick look.
"""

from __future__ import annotations

import time
from pathlib import Path

import torch
import typer
from rich.console import Console
from rich.progress import BarColumn, MofNCompleteColumn, Progress, TextColumn, TimeElapsedColumn, TimeRemainingColumn

from groundstation.errors import InputError
from groundstation.experiments import formation as formation_exp
from groundstation.experiments import healing as healing_exp
from groundstation.experiments import cvar_speed, planner_speed
from groundstation.experiments.allocator import keep_freed_memory
from groundstation.experiments.results import invoked_command, write_results
from groundstation.output_paths import writable_dir_option

# add_completion off: `gs` loads this group on demand as a command of its own (groundstation/cli/main.py)
app = typer.Typer(help="Benchmarks that reproduce the paper's tables; results go to DIR/NAME.json and DIR/NAME.md.",
                  no_args_is_help=True, add_completion=False)
_out = Console()


def _names(value: str, allowed: tuple[str, ...], flag: str) -> list[str]:
    names = [v.strip() for v in value.split(",") if v.strip()]
    bad = [n for n in names if n not in allowed]
    if bad or not names:
        raise InputError(f"expected a comma-separated list of {', '.join(allowed)}, found {value!r}", where=flag)
    return names


def _positive(value: int, flag: str) -> int:
    if value <= 0:
        raise InputError(f"expected a positive whole number, found {value}", where=flag)
    return value


def _device(value: str) -> str:
    try:
        device = torch.device(value)
    except RuntimeError:
        raise InputError(f"expected cpu or cuda[:index], found {value!r}", where="--device") from None
    if device.type == "cuda" and not torch.cuda.is_available():
        raise InputError("CUDA was asked for but this torch has no GPU", where="--device")
    if device.type not in ("cpu", "cuda"):
        raise InputError(f"expected cpu or cuda[:index], found {value!r}", where="--device")
    return value


def _progress() -> Progress:
    return Progress(TextColumn("{task.description}"), BarColumn(), MofNCompleteColumn(), TimeElapsedColumn(),
                    TimeRemainingColumn(), console=_out, transient=False)


def _threads(value: int | None) -> None:
    """Set the CPU threads, and keep large freed tensors in the heap (see experiments.allocator)."""
    if value is not None:
        torch.set_num_threads(_positive(value, "--threads"))
    keep_freed_memory()


def _gains_note(cfg_mapping: dict) -> str:
    a, r, b, c = cfg_mapping["attraction"], cfg_mapping["repulsion"], cfg_mapping["boundary"], cfg_mapping["collision"]
    d = cfg_mapping["dynamics"]
    return (
        f"Planner (same for every pattern; methods differ only in the density term): K = {cfg_mapping['samples']}, "
        f"H = {cfg_mapping['horizon']}, dt = {cfg_mapping['dt']} s, lambda = {cfg_mapping['temperature']}, "
        f"Sigma_U^(1/2) = {cfg_mapping['noise_std']} m/s^2; |v| <= {d['max_speed']} m/s, |a| <= {d['max_accel']} m/s^2; "
        f"boundary w_b = {b['weight']}, kappa_b = {b['kappa']}, lambda_b = {b['linear']}, eps = {b['margin']} m; "
        f"attraction gamma_a = {a['gain']}, h = {a['bandwidth']} m, r_occupy = {a['r_occupy']} m, grid {a['grid_spacing']} m ({a['method']}); "
        f"repulsion gamma_r = {r['gain']}, h = {r['bandwidth']} m; control effort {cfg_mapping['control_effort']['weight']}; "
        f"velocity (hover) {cfg_mapping['velocity']['weight']} per (m/s)^2; "
        f"collision ({c['potential']}) gain {c['gain']}, margin {c['margin']} m, crash penalty {c['crash_penalty']}; "
        f"neighbours: nearest {cfg_mapping['max_neighbours']} within {cfg_mapping['sensing_radius']} m. "
        "Full settings: the JSON's `planner`."
    )


@app.command("formation")
def formation(
    trials: int = typer.Option(10, help="Trials per (pattern, method); trial b starts from seed + b."),
    patterns: str = typer.Option(",".join(formation_exp.PATTERNS), help="Comma-separated patterns."),
    methods: str = typer.Option(",".join(formation_exp.METHODS), help="Comma-separated methods."),
    samples: int = typer.Option(1024, help="K, sampled control sequences per agent and cycle."),
    steps: int = typer.Option(100, help="Steps of 0.1 s per trial."),
    device: str = typer.Option("cpu", help="Torch device (cpu, cuda)."),
    seed: int = typer.Option(0, help="First trial seed; also seeds the sampler and the process noise."),
    out: Path = typer.Option(Path("results"), help="Directory for formation.json, formation.md and the PNGs.",
                             callback=writable_dir_option),
    plots: bool = typer.Option(True, help="Write the PNGs."),
    threads: int | None = typer.Option(None, help="Torch CPU threads (default: torch's choice)."),
    hover: float | None = typer.Option(None, help="Override the hover (velocity) weight of every method (sensitivity runs)."),
) -> None:
    """Experiment 1: 30 agents form circle, square, star, A and 8 (paper Table "Density Field Formation Control")."""
    _threads(threads)
    pats = _names(patterns, formation_exp.PATTERNS, "--patterns")
    meths = _names(methods, formation_exp.METHODS, "--methods")
    if hover is not None and not hover >= 0:
        raise InputError(f"expected a number >= 0, found {hover}", where="--hover")
    protocol = formation_exp.FormationProtocol(trials=_positive(trials, "--trials"), steps=_positive(steps, "--steps"),
                                               samples=_positive(samples, "--samples"), seed=seed, device=_device(device),
                                               hover_weight=hover)
    began = time.perf_counter()
    with _progress() as progress:
        task = progress.add_task("formation", total=len(pats) * len(meths) * protocol.steps)

        def tick(pattern: str, method: str, t: int) -> None:
            progress.update(task, advance=1, description=f"formation {pattern}/{method}")

        rows, runs = formation_exp.run_formation(protocol, pats, meths, on_step=tick)
    cfg = formation_exp.method_config(meths[0], protocol).to_mapping()
    cfg.pop("energies")
    command = invoked_command()
    payload = {
        "experiment": "formation",
        "command": command,
        "protocol": {"agents": protocol.agents, "trials": protocol.trials, "steps": protocol.steps, "samples": protocol.samples,
                     "horizon": protocol.horizon, "seed": protocol.seed, "dt": 0.1, "workspace_m": protocol.workspace,
                     "min_start_distance_m": protocol.min_start_distance, "area_per_agent_m2": protocol.area_per_agent,
                     "final_steps": protocol.final_steps, "process_noise_std": protocol.process_noise_std,
                     "device": protocol.device, "threads": torch.get_num_threads(),
                     "method_energies": {m: list(formation_exp.METHOD_ENERGIES[m]) for m in meths}},
        "planner": cfg,
        "rows": rows,
        "paper": formation_exp.paper_rows(pats, meths),
        "wall_time_s": time.perf_counter() - began,
    }
    markdown = formation_exp.formation_markdown(rows, command, protocol, _gains_note(cfg))
    if plots:
        from groundstation.experiments.plots import coverage_overview, formation_figure, formation_overview

        shapes = {p: formation_exp.centred_pattern(p, protocol.agents, protocol.area_per_agent) for p in pats}
        pictures = [formation_figure(runs[(p, m)], shapes[p], 0, f"{p} / {m}", out / f"formation_{p}_{m}.png") for p in pats for m in meths]
        pictures.append(formation_overview(runs, shapes, meths, 0, out / "formation_overview.png"))
        pictures.append(coverage_overview(runs, pats, meths, out / "formation_coverage.png"))
        payload["figures"] = [str(p) for p in pictures]
        markdown += "\n\n" + "\n".join(f"![{p.stem}]({p.name})" for p in pictures[-2:])
    json_path, md_path = write_results(out, "formation", payload, markdown)
    _out.print(f"wrote {json_path} and {md_path}")


@app.command("healing")
def healing(
    trials: int = typer.Option(10, help="Trials per (loss, method)."),
    methods: str = typer.Option(",".join(formation_exp.METHODS), help="Comma-separated methods."),
    samples: int = typer.Option(1024, help="K, sampled control sequences per agent and cycle."),
    steps: int = typer.Option(120, help="Steps in all (the loss happens before --loss-step)."),
    loss_step: int = typer.Option(60, help="Agents are removed before this step (needs >= 5 steps before it)."),
    device: str = typer.Option("cpu", help="Torch device (cpu, cuda)."),
    seed: int = typer.Option(0, help="First trial seed; also seeds the sampler, process noise and removals."),
    out: Path = typer.Option(Path("results"), help="Directory for healing.json, healing.md and the PNGs.",
                             callback=writable_dir_option),
    plots: bool = typer.Option(True, help="Write the PNGs."),
    threads: int | None = typer.Option(None, help="Torch CPU threads (default: torch's choice)."),
) -> None:
    """Experiment 2: A pattern, 10/20/50 % of the agents removed at step 60 (paper Table "Formation Self-Healing")."""
    _threads(threads)
    meths = _names(methods, formation_exp.METHODS, "--methods")
    if loss_step < 5:
        raise InputError(f"expected at least 5 (the pre-loss window is the 5 steps before it), found {loss_step}", where="--loss-step")
    if steps <= loss_step:
        raise InputError(f"expected more steps than --loss-step ({loss_step}), found {steps}", where="--steps")
    f = formation_exp.FormationProtocol(trials=_positive(trials, "--trials"), steps=steps, samples=_positive(samples, "--samples"),
                                        seed=seed, device=_device(device))
    protocol = healing_exp.HealingProtocol(formation=f, loss_step=loss_step, pre_window=(loss_step - 5, loss_step))
    began = time.perf_counter()
    with _progress() as progress:
        task = progress.add_task("healing", total=len(meths) * steps)
        rows, runs = healing_exp.run_healing(protocol, meths, on_step=lambda m, t: progress.update(task, advance=1, description=f"healing {m}"))
    cfg = formation_exp.method_config(meths[0], f).to_mapping()
    cfg.pop("energies")
    command = invoked_command()
    payload = {
        "experiment": "healing",
        "command": command,
        "protocol": {"agents": f.agents, "trials": f.trials, "steps": steps, "samples": f.samples, "horizon": f.horizon,
                     "seed": seed, "dt": 0.1, "pattern": protocol.pattern, "loss_step": loss_step,
                     "pre_window": list(protocol.pre_window), "final_steps": f.final_steps, "losses": list(protocol.losses),
                     "process_noise_std": f.process_noise_std, "device": f.device, "threads": torch.get_num_threads(),
                     "method_energies": {m: list(formation_exp.METHOD_ENERGIES[m]) for m in meths}},
        "planner": cfg,
        "rows": rows,
        "paper": healing_exp.paper_rows(meths, protocol.losses),
        "wall_time_s": time.perf_counter() - began,
    }
    markdown = healing_exp.healing_markdown(rows, command, protocol, _gains_note(cfg))
    if plots:
        from groundstation.experiments.plots import healing_figure

        shape = formation_exp.centred_pattern(protocol.pattern, f.agents, f.area_per_agent)
        pictures = [healing_figure(runs[m], shape, protocol.losses, f.trials, loss_step, m, out / f"healing_{m}.png") for m in meths]
        payload["figures"] = [str(p) for p in pictures]
        markdown += "\n\n" + "\n".join(f"![{p.stem}]({p.name})" for p in pictures)
    json_path, md_path = write_results(out, "healing", payload, markdown)
    _out.print(f"wrote {json_path} and {md_path}")


@app.command("planner")
def planner(
    repeats: int = typer.Option(10, help="Timed cycles of ours per setting (median reported)."),
    configs: str = typer.Option(",".join([*(s.name for s in planner_speed.SETTINGS), cvar_speed.NAME]), help="Comma-separated settings."),
    reference_agents: int | None = typer.Option(None, help="Agents the reference is timed on (scaled to the swarm); default: 30 for swarm, 3 for paper_simulation."),
    device: str = typer.Option("cpu", help="Torch device (cpu, cuda)."),
    out: Path = typer.Option(Path("results"), help="Directory for planner.json and planner.md.",
                             callback=writable_dir_option),
    threads: int | None = typer.Option(None, help="Torch CPU threads (default: torch's choice)."),
) -> None:
    """Planner speed: one swarm cycle of ours against a straightforward Algorithm 1 (EVALUATION.md "Planner speed")."""
    _threads(threads)
    names = _names(configs, (*(s.name for s in planner_speed.SETTINGS), cvar_speed.NAME), "--configs")
    _device(device)
    began = time.perf_counter()
    rows = []
    with _progress() as progress:
        task = progress.add_task("planner", total=len(names) + 1)
        for setting in planner_speed.SETTINGS:
            if setting.name not in names:
                continue
            progress.update(task, description=f"planner {setting.name}")
            timed = reference_agents or (3 if setting.name == "paper_simulation" else setting.agents)
            rows.append(planner_speed.time_setting(setting, repeats=_positive(repeats, "--repeats"), reference_agents=timed, device=device))
            progress.advance(task)
        if cvar_speed.NAME in names:
            progress.update(task, description=f"planner {cvar_speed.NAME}")
            rows.append(cvar_speed.time_cvar_setting(repeats=repeats, reference_agents=reference_agents, device=device))
            progress.advance(task)
        progress.update(task, description="planner approximation error")
        error = planner_speed.approximation_error(device=device)
        progress.advance(task)
    command = invoked_command()
    payload = {"experiment": "planner", "command": command,
               "protocol": {"repeats": repeats, "device": device, "threads": torch.get_num_threads(), "scene": "30 agents over the A pattern"},
               "rows": rows, "approximation_error": error, "wall_time_s": time.perf_counter() - began}
    json_path, md_path = write_results(out, "planner", payload, planner_speed.planner_markdown(rows, error, command))
    for r in rows:
        _out.print(f"{r['config']}: ours {r['ours_ms']:.1f} ms, reference {r['reference_ms']:.0f} ms, speedup {r['speedup']:.1f}x")
    _out.print(f"wrote {json_path} and {md_path}")


from groundstation.cli.bench_collision_cmd import collision, cvar  # noqa: E402  (Experiments 3 and 4)

app.command("collision")(collision)
app.command("cvar")(cvar)

from groundstation.cli.bench_mission_cmd import fixedwing, sysu  # noqa: E402  (Experiments 5 and 6)

app.command("sysu")(sysu)
app.command("fixedwing")(fixedwing)

from groundstation.cli.bench_coverage_cmd import coverage  # noqa: E402  (the metric's reference arrangements)

app.command("coverage")(coverage)

from groundstation.cli.bench_wallclock_cmd import wallclock_bench  # noqa: E402  (the runtime's wall-clock target)

app.command("wallclock")(wallclock_bench)
