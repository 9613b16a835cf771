"""`gs patterns ...`: list the pattern library and draw patterns to PNG files."""

from __future__ import annotations

import math
from pathlib import Path
from typing import Optional

import typer
from rich.console import Console
from rich.table import Table

from groundstation.errors import InputError
from groundstation.output_paths import writable_dir_option, writable_file_option
from groundstation.patterns import LIBRARY_NAMES, SIZE_MEANING, build_pattern, canonical_name
from groundstation.patterns.lattice import MAX_LATTICE_POINTS
from groundstation.patterns.pattern import Pattern

# add_completion off: `gs` loads this group on demand as a command of its own (groundstation/cli/main.py)
app = typer.Typer(help="The pattern library: list shapes, draw them with their inside lattice.", no_args_is_help=True,
                  add_completion=False)
_out = Console()

DEFAULT_AGENTS = 30  # EVALUATION.md protocol size, used when no size, area or agents is given


def _describe(name: str, size: Optional[float], area: Optional[float]) -> dict:
    if canonical_name(name) is None:
        raise InputError(f"unknown shape {name!r}; library: {', '.join(LIBRARY_NAMES)}", where="NAME")
    if size is not None and area is not None:
        raise InputError("give --size or --area, not both", where="--size")
    desc: dict = {"name": name}
    if size is not None:
        desc["size"] = size
    if area is not None:
        desc["area"] = area
    return desc


def _round_up(value: float) -> float:
    """value rounded up to two significant digits: the finest spacing a message offers must itself be taken."""
    scale = 10.0 ** (1 - math.floor(math.log10(value)))
    return math.ceil(value * scale) / scale


def _check_spacing(spacing: float, pattern: Pattern) -> None:
    """--spacing against the lattice that the picture and its area sample over the pattern's bounding box."""
    xmin, ymin, xmax, ymax = pattern.bounds
    width, height = xmax - xmin, ymax - ymin
    extent = max(width, height)
    # coarser than the pattern, the lattice holds at most one point of it: no inside to draw, no area to measure
    if spacing > extent:
        raise InputError(f"expected at most the pattern's extent ({extent:.3g} m), found {spacing:g}",
                         where="--spacing")
    # lattice_points refuses a box of more than MAX_LATTICE_POINTS (a ValueError, so a traceback here); per axis it
    # counts at most extent / spacing + 1 points (whole lattice steps, rounded with a 1e-9 tolerance)
    k = 1.000001
    points = (width / spacing + k) * (height / spacing + k)
    if points > MAX_LATTICE_POINTS:
        # the spacing s at which (width / s + k) (height / s + k) = MAX_LATTICE_POINTS: a quadratic in 1 / s
        a, b, c = width * height, k * (width + height), k * k - MAX_LATTICE_POINTS
        finest = _round_up(2 * a / (math.sqrt(b * b - 4 * a * c) - b))
        raise InputError(f"expected at least {finest:g} m for this {width:.3g} x {height:.3g} m pattern: at "
                         f"{spacing:g} m its lattice is {points:.2g} points, more than the {MAX_LATTICE_POINTS:g} "
                         "it samples", where="--spacing")


@app.command("list")
def list_shapes() -> None:
    """List the library shapes and what `size` means for each."""
    area = DEFAULT_AGENTS * 0.6
    table = Table("name", "size means", f"size at {DEFAULT_AGENTS} agents ({area:g} m^2)")
    for name in LIBRARY_NAMES:
        scale = build_pattern({"name": name}, agents=DEFAULT_AGENTS).scale
        table.add_row(name, SIZE_MEANING[name], f"{scale:.2f} m")
    _out.print(table)
    _out.print("Names are case-insensitive. Sizing: size (m), area (m^2) or agents x 0.6 m^2 (EVALUATION.md).")


@app.command("show")
def show(
    name: str = typer.Argument(..., help="library shape, e.g. A, 8, star (case-insensitive)"),
    out: Path = typer.Option(Path("pattern.png"), "--out", "-o", help="PNG file to write",
                             callback=writable_file_option),
    size: Optional[float] = typer.Option(None, "--size", help="metres (height for letters, diameter/side for shapes)"),
    area: Optional[float] = typer.Option(None, "--area", help="target area in m^2, measured on the lattice"),
    agents: Optional[int] = typer.Option(None, "--agents", help="size to agents x area-per-agent (default 30 agents)"),
    area_per_agent: float = typer.Option(0.6, "--area-per-agent", help="m^2 per agent"),
    spacing: float = typer.Option(0.05, "--spacing", help="inside-lattice spacing in metres"),
) -> None:
    """Draw one pattern (region, boundary, inside lattice) to a PNG with its area in the title."""
    from groundstation.patterns.plot import area_title, save_pattern_png  # matplotlib only when drawing

    if not (math.isfinite(spacing) and spacing > 0):  # nan passes `spacing <= 0`, and inf draws an empty lattice
        raise InputError(f"expected a positive number, found {spacing}", where="--spacing")
    desc = _describe(name, size, area)
    if size is None and area is None and agents is None:
        agents = DEFAULT_AGENTS
    pattern = build_pattern(desc, agents=agents if size is None and area is None else None,
                            area_per_agent=area_per_agent, where="pattern")
    _check_spacing(spacing, pattern)
    path = save_pattern_png(pattern, out, area_title(canonical_name(name) or name, pattern, spacing), spacing)
    _out.print(f"wrote {path}")


@app.command("gallery")
def gallery(
    out_dir: Path = typer.Option(Path("docs/img/patterns"), "--out-dir", help="folder for one PNG per shape and gallery.png",
                                 callback=writable_dir_option),
    agents: int = typer.Option(DEFAULT_AGENTS, "--agents", help="size every shape to agents x 0.6 m^2"),
) -> None:
    """Draw every library shape (one PNG each) and a combined gallery.png."""
    from groundstation.patterns.plot import area_title, save_gallery_png, save_pattern_png

    if agents <= 0:
        raise InputError(f"expected a positive number of agents, found {agents}", where="--agents")
    patterns = {name: build_pattern({"name": name}, agents=agents) for name in LIBRARY_NAMES}
    for name, pattern in patterns.items():
        save_pattern_png(pattern, out_dir / f"{name}.png", area_title(name, pattern))
    path = save_gallery_png(patterns, out_dir / "gallery.png")
    _out.print(f"wrote {len(patterns)} pictures and {path}")

