"""`gs bench sysu` (Experiment 5) and `gs bench fixedwing` (Experiment 6), registered on `gs bench`.

Both fly a mission file in the batch simulator (groundstation.experiments.mission_sim): its phases
as moving patterns ending at waypoints, its obstacles seen through a UKF, its planner section.
"""

from __future__ import annotations

from pathlib import Path

import typer

from groundstation.cli.bench_cmd import _device, _out, _positive, _progress, _threads
from groundstation.experiments import fixed_wing as fixed_wing_exp
from groundstation.experiments import sysu as sysu_exp
from groundstation.experiments.mission_sim import MissionSchedule, planner_config
from groundstation.experiments.results import invoked_command
from groundstation.mission import load_mission
from groundstation.output_paths import writable_dir_option


def _steps(mission_path: Path) -> int:
    """How many steps the mission's schedule takes (for the progress bar)."""
    mission = load_mission(mission_path)
    return MissionSchedule.from_mission(mission, planner_config(mission, samples=None, seed=0, device="cpu").dt).steps


def sysu(
    mission: Path = typer.Option(sysu_exp.DEFAULT_MISSION, help="The S-Y-S-U mission file."),
    trials: int = typer.Option(10, help="Trials in the batch (they differ by process and measurement noise)."),
    samples: int | None = typer.Option(None, help="K per agent and cycle (default: the mission's planner.samples)."),
    final_steps: int = typer.Option(10, help="Steps at the end of each phase whose coverage is averaged."),
    device: str = typer.Option("cpu", help="Torch device (cpu, cuda)."),
    seed: int = typer.Option(0, help="Seeds the sampler, the process noise and the obstacle measurements."),
    out: Path = typer.Option(Path("results"), help="Directory for sysu.json, sysu.md and the PNGs.",
                             callback=writable_dir_option),
    plots: bool = typer.Option(True, help="Write the PNGs."),
    threads: int | None = typer.Option(None, help="Torch CPU threads (default: torch's choice)."),
) -> None:
    """Experiment 5: 30 agents fly S, Y, S, U as moving patterns through 15 obstacles (paper "Comprehensive Evaluation")."""
    _threads(threads)
    protocol = sysu_exp.SysuProtocol(mission=mission, trials=_positive(trials, "--trials"),
                                     samples=None if samples is None else _positive(samples, "--samples"),
                                     final_steps=_positive(final_steps, "--final-steps"), seed=seed, device=_device(device))
    with _progress() as progress:
        task = progress.add_task("sysu", total=_steps(mission))
        payload = sysu_exp.bench(protocol, out, plots=plots, command=invoked_command(), on_step=lambda t: progress.advance(task))
    for row in payload["rows"]:
        _out.print(f"{row['phase']} ({row['pattern']}): coverage {100 * row['coverage_mean']:.1f} %")
    _out.print(f"survival {100 * payload['summary']['survival_mean']:.1f} %; wrote {out / 'sysu.json'} and {out / 'sysu.md'}")


def fixedwing(
    mission: Path = typer.Option(fixed_wing_exp.DEFAULT_MISSION, help="The fixed-wing mission file."),
    trials: int = typer.Option(3, help="Trials in the batch (they differ by process and measurement noise)."),
    samples: int | None = typer.Option(None, help="K per agent and cycle (default: the mission's planner.samples)."),
    device: str = typer.Option("cpu", help="Torch device (cpu, cuda)."),
    seed: int = typer.Option(0, help="Seeds the sampler, the process noise and the obstacle measurements."),
    out: Path = typer.Option(Path("results"), help="Directory for fixedwing.json, fixedwing.md and the PNGs.",
                             callback=writable_dir_option),
    plots: bool = typer.Option(True, help="Write the PNGs."),
    threads: int | None = typer.Option(None, help="Torch CPU threads (default: torch's choice)."),
) -> None:
    """Experiment 6: 8 fixed-wing agents (unicycle) fly seven phases (paper "Generalization to Fixed-Wing UAVs")."""
    _threads(threads)
    protocol = fixed_wing_exp.FixedWingProtocol(mission=mission, trials=_positive(trials, "--trials"),
                                                samples=None if samples is None else _positive(samples, "--samples"),
                                                seed=seed, device=_device(device))
    with _progress() as progress:
        task = progress.add_task("fixedwing", total=_steps(mission))
        payload = fixed_wing_exp.bench(protocol, out, plots=plots, command=invoked_command(), on_step=lambda t: progress.advance(task))
    total = payload["rows"][-1]
    _out.print(f"collisions {total['collisions']}, spacing min {total['min_spacing_m']:.2f} m / mean {total['mean_spacing_m']:.2f} m, "
               f"speed >= {total['min_speed_mps']:.2f} m/s, turn rate <= {total['max_turn_rate_radps']:.3f} rad/s (limits checked)")
    _out.print(f"wrote {out / 'fixedwing.json'} and {out / 'fixedwing.md'}")
