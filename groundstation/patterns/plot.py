"""Pictures of patterns: region, boundary (Phi = 0) and a subsample of the inside lattice (matplotlib, Agg)."""

from __future__ import annotations

import math
from pathlib import Path

import matplotlib

matplotlib.use("Agg")  # files only: no display on a ground station server

import matplotlib.pyplot as plt  # noqa: E402
import torch  # noqa: E402
from matplotlib.axes import Axes  # noqa: E402

from groundstation.patterns.lattice import DEFAULT_SPACING, inside_lattice, lattice_points  # noqa: E402
from groundstation.patterns.pattern import Pattern  # noqa: E402


def draw_pattern(ax: Axes, pattern: Pattern, title: str, spacing: float = DEFAULT_SPACING, max_dots: int = 1200) -> None:
    """Draw the region (filled), its boundary and every k-th inside lattice point (k chosen to show at most ~max_dots)."""
    xmin, ymin, xmax, ymax = pattern.bounds
    pad = 0.08 * max(xmax - xmin, ymax - ymin)
    view = (xmin - pad, ymin - pad, xmax + pad, ymax + pad)
    grid_step = max(view[2] - view[0], view[3] - view[1]) / 400
    grid = lattice_points(view, grid_step)
    nx = int(round((grid[:, 0].max().item() - grid[:, 0].min().item()) / grid_step)) + 1
    phi = pattern.sdf(grid).reshape(-1, nx)
    gx, gy = grid[:, 0].reshape(-1, nx), grid[:, 1].reshape(-1, nx)
    ax.contourf(gx, gy, phi, levels=[phi.min().item() - 1, 0.0], colors=["#c9dcf0"])
    ax.contour(gx, gy, phi, levels=[0.0], colors=["#1f4e79"], linewidths=1.5)

    inside = inside_lattice(pattern, spacing, dtype=torch.float64)
    k = max(1, math.ceil(math.sqrt(len(inside) / max_dots)))
    index = torch.round(inside / spacing).long()
    shown = inside[(index[:, 0] % k == 0) & (index[:, 1] % k == 0)]
    ax.plot(shown[:, 0], shown[:, 1], ".", color="#d95f02", markersize=2.0)
    ax.set_title(title, fontsize=9)
    ax.set_aspect("equal")
    ax.set_xlim(view[0], view[2])
    ax.set_ylim(view[1], view[3])
    ax.set_xlabel("x [m]", fontsize=8)
    ax.set_ylabel("y [m]", fontsize=8)
    ax.tick_params(labelsize=7)
    shown_text = f"1 in {k}x{k} of" if k > 1 else "all"
    ax.text(0.01, 0.01, f"dots: {shown_text} {len(inside)} lattice points ({spacing} m)",
            transform=ax.transAxes, fontsize=6, color="#555555")


def area_title(name: str, pattern: Pattern, spacing: float = DEFAULT_SPACING) -> str:
    """'<name>: area <A> m^2' with A measured on the lattice."""
    area = len(inside_lattice(pattern, spacing, dtype=torch.float64)) * spacing ** 2
    return f"{name}: area {area:.2f} m$^2$"


def save_pattern_png(pattern: Pattern, path: str | Path, title: str, spacing: float = DEFAULT_SPACING) -> Path:
    """Write one pattern's picture to path (PNG); returns the path."""
    fig, ax = plt.subplots(figsize=(5, 5), dpi=120)
    draw_pattern(ax, pattern, title, spacing)
    return _save(fig, path)


def save_gallery_png(patterns: dict[str, Pattern], path: str | Path, spacing: float = DEFAULT_SPACING, columns: int = 5) -> Path:
    """Write a grid of pictures, one per named pattern, to path (PNG); returns the path."""
    rows = math.ceil(len(patterns) / columns)
    fig, axes = plt.subplots(rows, columns, figsize=(3.2 * columns, 3.3 * rows), dpi=100, squeeze=False)
    for ax, (name, pattern) in zip(axes.flat, patterns.items()):
        draw_pattern(ax, pattern, area_title(name, pattern, spacing), spacing, max_dots=400)
    for ax in list(axes.flat)[len(patterns):]:
        ax.axis("off")
    return _save(fig, path)


def _save(fig, path: str | Path) -> Path:
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.tight_layout()
    fig.savefig(path, format="png")
    plt.close(fig)
    return path
