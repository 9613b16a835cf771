"""`gs bench planner`, registered on `gs bench`: one swarm cycle of ours timed against a straightforward Algorithm 1
(EVALUATION.md "Planner speed"), as a ratio measured in the same run."""

from __future__ import annotations

import time
from pathlib import Path
from typing import Annotated, Optional

import torch
import typer

from groundstation.cli.bench_options import (DeviceOpt, OutOpt, ThreadsOpt, console, names, positive, progress_bar,
                                             use_threads)
from groundstation.experiments import cvar_speed, planner_speed
from groundstation.experiments.results import invoked_command, write_results


SETTINGS = (*(s.name for s in planner_speed.SETTINGS), cvar_speed.NAME)


def planner(
    repeats: Annotated[int, typer.Option(help="Timed cycles of ours per setting (median reported).")] = 10,
    configs: Annotated[str, typer.Option(help="Comma-separated settings.")] = ",".join(SETTINGS),
    reference_agents: Annotated[Optional[int], typer.Option(
        help="Agents the reference is timed on (scaled to the swarm); default: 30 for swarm, 3 for "
             "paper_simulation.")] = None,
    device: DeviceOpt = "cpu",
    out: OutOpt = Path("results"),
    threads: ThreadsOpt = None,
) -> None:
    """Planner speed: one swarm cycle of ours against a straightforward Algorithm 1 (EVALUATION.md "Planner speed")."""
    use_threads(threads)
    chosen = names(configs, SETTINGS, "--configs")
    positive(repeats, "--repeats")
    if reference_agents is not None:
        positive(reference_agents, "--reference-agents")
    began = time.perf_counter()
    rows = []
    with progress_bar() as progress:
        task = progress.add_task("planner", total=len(chosen) + 1)
        for setting in planner_speed.SETTINGS:
            if setting.name not in chosen:
                continue
            progress.update(task, description=f"planner {setting.name}")
            timed = reference_agents or (3 if setting.name == "paper_simulation" else setting.agents)
            rows.append(planner_speed.time_setting(setting, repeats=repeats, reference_agents=timed, device=device))
            progress.advance(task)
        if cvar_speed.NAME in chosen:
            progress.update(task, description=f"planner {cvar_speed.NAME}")
            rows.append(cvar_speed.time_cvar_setting(repeats=repeats, reference_agents=reference_agents, device=device))
            progress.advance(task)
        progress.update(task, description="planner approximation error")
        error = planner_speed.approximation_error(device=device)
        progress.advance(task)
    command = invoked_command()
    payload = {"experiment": "planner", "command": command,
               "protocol": {"repeats": repeats, "device": device, "threads": torch.get_num_threads(),
                            "scene": "30 agents over the A pattern"},
               "rows": rows, "approximation_error": error, "wall_time_s": time.perf_counter() - began}
    json_path, md_path = write_results(out, "planner", payload, planner_speed.planner_markdown(rows, error, command))
    for r in rows:
        console.print(f"{r['config']}: ours {r['ours_ms']:.1f} ms, reference {r['reference_ms']:.0f} ms, "
                      f"speedup {r['speedup']:.1f}x")
    console.print(f"wrote {json_path} and {md_path}")
