"""`gs bench coverage`: what fixed arrangements of the protocol's swarm reach on each pattern under the metrics.

For each pattern (sized to agents x area_per_agent, EVALUATION.md "Pattern sizing") and each of `starts`
seeded starts: the centroidal Voronoi (Lloyd) arrangement and the coverage-optimised one grown from it
(groundstation.metrics.arrangements), with their coverage and uniformity. The table reads a formation's
coverage against the shape's own ceiling: the paper's per-pattern figures differ by shape, and so does
what an even spread of the same agents covers.
"""

from __future__ import annotations

import statistics
import time
from collections.abc import Callable
from dataclasses import asdict, dataclass
from pathlib import Path
from typing import Any

import torch

from groundstation.experiments.results import markdown_table, number, percent, write_results
from groundstation.metrics import cover_radius, coverage, uniformity
from groundstation.metrics.arrangements import coverage_arrangement, lloyd_arrangement
from groundstation.patterns import build_pattern, inside_lattice, pattern_area

DEFAULT_PATTERNS = ("circle", "square", "star", "A", "8", "S", "Y", "U")  # Experiments 1 and 5


@dataclass(frozen=True)
class CoverageReferenceProtocol:
    patterns: tuple[str, ...] = DEFAULT_PATTERNS
    agents: int = 30
    area_per_agent: float = 0.6
    starts: int = 8
    steps: int = 1500  # optimisation steps from each Lloyd arrangement
    seed: int = 0


def _spread(values: list[float], prefix: str) -> dict[str, float]:
    return {f"{prefix}_mean": statistics.fmean(values), f"{prefix}_min": min(values), f"{prefix}_max": max(values)}


def pattern_row(name: str, protocol: CoverageReferenceProtocol,
                on_start: Callable[[], None] | None = None) -> dict[str, Any]:
    """One pattern's figures over the protocol's starts (fractions as fractions)."""
    pattern = build_pattern({"name": name}, agents=protocol.agents, area_per_agent=protocol.area_per_agent)
    lattice = inside_lattice(pattern, dtype=torch.float64)
    area = pattern_area(pattern)
    r = cover_radius(area, protocol.agents)
    figures: dict[str, list[float]] = {k: [] for k in ("lloyd_coverage", "lloyd_uniformity", "optimised_coverage",
                                                         "optimised_uniformity")}
    for start in range(protocol.starts):
        lloyd = lloyd_arrangement(lattice, protocol.agents, torch.Generator().manual_seed(protocol.seed + start))
        optimised = coverage_arrangement(pattern, lattice, r, lloyd, steps=protocol.steps)
        for kind, p in (("lloyd", lloyd), ("optimised", optimised)):
            figures[f"{kind}_coverage"].append(coverage(p, lattice, r).item())
            figures[f"{kind}_uniformity"].append(uniformity(p).item())
        if on_start is not None:
            on_start()
    row: dict[str, Any] = {"pattern": name, "area_m2": area, "r_cover_m": r}
    for key, values in figures.items():
        row.update(_spread(values, key))
        row[f"{key}_per_start"] = values
    return row


def _pct(value: float) -> str:
    return f"{100 * value:.2f}"  # two decimals: the shapes' ceilings differ by tenths of a point


def _range(row: dict[str, Any], key: str) -> str:
    return f"{_pct(row[f'{key}_mean'])} ({_pct(row[f'{key}_min'])}-{_pct(row[f'{key}_max'])})"


def coverage_markdown(rows: list[dict[str, Any]], command: str, protocol: CoverageReferenceProtocol) -> str:
    table = markdown_table(
        ["pattern", "area (m^2)", "r_cover (m)", "Lloyd coverage % mean (min-max)", "Lloyd uniformity %",
         "coverage-optimised coverage % mean (min-max)", "coverage-optimised uniformity %"],
        [[r["pattern"], number(r["area_m2"]), number(r["r_cover_m"], 3), _range(r, "lloyd_coverage"),
          percent(r["lloyd_uniformity_mean"]), _range(r, "optimised_coverage"), percent(r["optimised_uniformity_mean"])]
         for r in rows])
    return (f"# Coverage reference: {protocol.agents} agents, {protocol.area_per_agent} m^2 each\n\n`{command}`\n\n"
            f"{table}\n\n{protocol.starts} seeded starts per pattern "
            f"(seeds {protocol.seed}-{protocol.seed + protocol.starts - 1}). "
            "Lloyd: the centroidal Voronoi arrangement on the pattern's inside lattice (a local optimum, which depends "
            f"on the start). Coverage-optimised: Lloyd's arrangement after {protocol.steps} gradient steps on the "
            "coverage shortfall, every agent kept inside the pattern. Metrics as in EVALUATION.md.\n")


def bench(protocol: CoverageReferenceProtocol, out: Path, *, command: str,
          on_start: Callable[[], None] | None = None) -> dict[str, Any]:
    """Measure every pattern of the protocol and write out/coverage.json, out/coverage.md -> the JSON payload."""
    began = time.perf_counter()
    rows = [pattern_row(name, protocol, on_start) for name in protocol.patterns]
    payload = {"experiment": "coverage", "command": command, "protocol": asdict(protocol), "rows": rows,
               "wall_time_s": time.perf_counter() - began}
    write_results(out, "coverage", payload, coverage_markdown(rows, command, protocol))
    return payload
