"""`gs bench coverage`: the coverage a fixed arrangement reaches on each pattern, registered on `gs bench`."""

from __future__ import annotations

from pathlib import Path
from typing import Annotated

import typer

from groundstation.cli.bench_options import (OutOpt, ThreadsOpt, console, positive, progress_bar, seed_option,
                                             use_threads)
from groundstation.errors import InputError
from groundstation.experiments import coverage_reference
from groundstation.experiments.results import invoked_command
from groundstation.patterns import LIBRARY_NAMES, canonical_name


def _patterns(value: str) -> tuple[str, ...]:
    names = [v.strip() for v in value.split(",") if v.strip()]
    unknown = [n for n in names if canonical_name(n) is None]
    if unknown or not names:
        raise InputError(f"expected a comma-separated list of library shapes ({', '.join(LIBRARY_NAMES)}), "
                         f"found {value!r}", where="--patterns")
    return tuple(canonical_name(n) or n for n in names)


def coverage(
    patterns: Annotated[str, typer.Option(
        help="Comma-separated library shapes.")] = ",".join(coverage_reference.DEFAULT_PATTERNS),
    agents: Annotated[int, typer.Option(help="Agents; each pattern is sized to agents x area-per-agent.")] = 30,
    area_per_agent: Annotated[float, typer.Option(help="m^2 per agent (EVALUATION.md).")] = 0.6,
    starts: Annotated[int, typer.Option(help="Seeded starts per pattern.")] = 8,
    steps: Annotated[int, typer.Option(help="Optimisation steps from each Lloyd arrangement.")] = 1500,
    seed: Annotated[int, seed_option("Seed of the first start (the others follow it).")] = 0,
    out: OutOpt = Path("results"),
    threads: ThreadsOpt = None,
) -> None:
    """Coverage reference: Lloyd and coverage-optimised arrangements of the swarm on each pattern (EVALUATION.md)."""
    use_threads(threads)
    if not area_per_agent > 0:
        raise InputError(f"expected a positive number, found {area_per_agent}", where="--area-per-agent")
    protocol = coverage_reference.CoverageReferenceProtocol(
        patterns=_patterns(patterns), agents=positive(agents, "--agents"), area_per_agent=area_per_agent,
        starts=positive(starts, "--starts"), steps=positive(steps, "--steps"), seed=seed)
    with progress_bar() as progress:
        task = progress.add_task("coverage", total=len(protocol.patterns) * protocol.starts)
        payload = coverage_reference.bench(protocol, out, command=invoked_command(),
                                           on_start=lambda: progress.advance(task))
    for row in payload["rows"]:
        console.print(f"{row['pattern']}: Lloyd {100 * row['lloyd_coverage_mean']:.2f} % "
                      f"({100 * row['lloyd_coverage_max']:.2f} best), coverage-optimised "
                      f"{100 * row['optimised_coverage_mean']:.2f} %")
    console.print(f"wrote {out / 'coverage.json'} and {out / 'coverage.md'}")
