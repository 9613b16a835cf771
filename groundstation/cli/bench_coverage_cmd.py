"""`gs bench coverage`: the coverage a fixed arrangement reaches on each pattern, registered on `gs bench`."""

from __future__ import annotations

from pathlib import Path

import typer

from groundstation.cli.bench_cmd import _out, _positive, _progress, _threads
from groundstation.errors import InputError
from groundstation.experiments import coverage_reference
from groundstation.experiments.results import invoked_command
from groundstation.output_paths import writable_dir_option
from groundstation.patterns import LIBRARY_NAMES, canonical_name


def _patterns(value: str) -> tuple[str, ...]:
    names = [v.strip() for v in value.split(",") if v.strip()]
    unknown = [n for n in names if canonical_name(n) is None]
    if unknown or not names:
        raise InputError(f"expected a comma-separated list of library shapes ({', '.join(LIBRARY_NAMES)}), "
                         f"found {value!r}", where="--patterns")
    return tuple(canonical_name(n) or n for n in names)


def coverage(
    patterns: str = typer.Option(",".join(coverage_reference.DEFAULT_PATTERNS), help="Comma-separated library shapes."),
    agents: int = typer.Option(30, help="Agents; each pattern is sized to agents x area-per-agent."),
    area_per_agent: float = typer.Option(0.6, help="m^2 per agent (EVALUATION.md)."),
    starts: int = typer.Option(8, help="Seeded starts per pattern."),
    steps: int = typer.Option(1500, help="Optimisation steps from each Lloyd arrangement."),
    seed: int = typer.Option(0, help="Seed of the first start (the others follow it)."),
    out: Path = typer.Option(Path("results"), help="Directory for coverage.json and coverage.md.",
                             callback=writable_dir_option),
    threads: int | None = typer.Option(None, help="Torch CPU threads (default: torch's choice)."),
) -> None:
    """Coverage reference: Lloyd and coverage-optimised arrangements of the swarm on each pattern (EVALUATION.md)."""
    _threads(threads)
    if not area_per_agent > 0:
        raise InputError(f"expected a positive number, found {area_per_agent}", where="--area-per-agent")
    protocol = coverage_reference.CoverageReferenceProtocol(
        patterns=_patterns(patterns), agents=_positive(agents, "--agents"), area_per_agent=area_per_agent,
        starts=_positive(starts, "--starts"), steps=_positive(steps, "--steps"), seed=seed)
    with _progress() as progress:
        task = progress.add_task("coverage", total=len(protocol.patterns) * protocol.starts)
        payload = coverage_reference.bench(protocol, out, command=invoked_command(),
                                           on_start=lambda: progress.advance(task))
    for row in payload["rows"]:
        _out.print(f"{row['pattern']}: Lloyd {100 * row['lloyd_coverage_mean']:.2f} % "
                   f"({100 * row['lloyd_coverage_max']:.2f} best), coverage-optimised "
                   f"{100 * row['optimised_coverage_mean']:.2f} %")
    _out.print(f"wrote {out / 'coverage.json'} and {out / 'coverage.md'}")
