"""`gs bench sysu` (Experiment 5) and `gs bench fixedwing` (Experiment 6), registered on `gs bench`.

Both fly a mission file in the batch simulator (groundstation.experiments.mission_sim): its phases
as moving patterns ending at waypoints, its obstacles seen through a UKF, its planner section.
"""

from __future__ import annotations

from pathlib import Path
from typing import Annotated, Optional

import typer

from groundstation.cli.bench_options import (DeviceOpt, OutOpt, PlotsOpt, ThreadsOpt, console, positive, progress_bar,
                                             seed_option, use_threads)
from groundstation.experiments import fixed_wing as fixed_wing_exp
from groundstation.experiments import sysu as sysu_exp
from groundstation.experiments.mission_sim import MissionSchedule, planner_config
from groundstation.experiments.results import invoked_command
from groundstation.mission import load_mission


# both benches fly a mission file in one batch: the same flags mean the same
TrialsOpt = Annotated[int, typer.Option(help="Trials in the batch (they differ by process and measurement noise).")]
MissionSamplesOpt = Annotated[Optional[int], typer.Option(help="K per agent and cycle (default: the mission's planner.samples).")]
SeedOpt = Annotated[int, seed_option("Seeds the sampler, the process noise and the obstacle measurements.")]


def _steps(mission_path: Path) -> int:
    """How many steps the mission's schedule takes (for the progress bar)."""
    mission = load_mission(mission_path)
    return MissionSchedule.from_mission(mission, planner_config(mission, samples=None, seed=0, device="cpu").dt).steps


def sysu(
    mission: Annotated[Path, typer.Option(help="The S-Y-S-U mission file.")] = sysu_exp.DEFAULT_MISSION,
    trials: TrialsOpt = 10,
    samples: MissionSamplesOpt = None,
    final_steps: Annotated[int, typer.Option(help="Steps at the end of each phase whose coverage is averaged.")] = 10,
    device: DeviceOpt = "cpu",
    seed: SeedOpt = 0,
    out: OutOpt = Path("results"),
    plots: PlotsOpt = True,
    threads: ThreadsOpt = None,
) -> None:
    """Experiment 5: 30 agents fly S, Y, S, U as moving patterns through 15 obstacles (paper "Comprehensive Evaluation")."""
    use_threads(threads)
    protocol = sysu_exp.SysuProtocol(mission=mission, trials=positive(trials, "--trials"),
                                     samples=None if samples is None else positive(samples, "--samples"),
                                     final_steps=positive(final_steps, "--final-steps"), seed=seed, device=device)
    with progress_bar() as progress:
        task = progress.add_task("sysu", total=_steps(mission))
        payload = sysu_exp.bench(protocol, out, plots=plots, command=invoked_command(), on_step=lambda t: progress.advance(task))
    for row in payload["rows"]:
        console.print(f"{row['phase']} ({row['pattern']}): coverage {100 * row['coverage_mean']:.1f} %")
    console.print(f"survival {100 * payload['summary']['survival_mean']:.1f} %; "
                  f"wrote {out / 'sysu.json'} and {out / 'sysu.md'}")


def fixedwing(
    mission: Annotated[Path, typer.Option(help="The fixed-wing mission file.")] = fixed_wing_exp.DEFAULT_MISSION,
    trials: TrialsOpt = 3,
    samples: MissionSamplesOpt = None,
    device: DeviceOpt = "cpu",
    seed: SeedOpt = 0,
    out: OutOpt = Path("results"),
    plots: PlotsOpt = True,
    threads: ThreadsOpt = None,
) -> None:
    """Experiment 6: 8 fixed-wing agents (unicycle) fly seven phases (paper "Generalization to Fixed-Wing UAVs")."""
    use_threads(threads)
    protocol = fixed_wing_exp.FixedWingProtocol(mission=mission, trials=positive(trials, "--trials"),
                                                samples=None if samples is None else positive(samples, "--samples"),
                                                seed=seed, device=device)
    with progress_bar() as progress:
        task = progress.add_task("fixedwing", total=_steps(mission))
        payload = fixed_wing_exp.bench(protocol, out, plots=plots, command=invoked_command(), on_step=lambda t: progress.advance(task))
    total = payload["rows"][-1]
    console.print(f"collisions {total['collisions']}, spacing min {total['min_spacing_m']:.2f} m / "
                  f"mean {total['mean_spacing_m']:.2f} m, speed >= {total['min_speed_mps']:.2f} m/s, "
                  f"turn rate <= {total['max_turn_rate_radps']:.3f} rad/s (limits checked)")
    console.print(f"wrote {out / 'fixedwing.json'} and {out / 'fixedwing.md'}")
