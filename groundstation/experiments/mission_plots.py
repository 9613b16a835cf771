"""Pictures of flown missions (Experiments 5 and 6): panoramic trajectories with formation snapshots,
per-phase close-ups, and the time series behind the tables (matplotlib, PNG files only)."""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path

import matplotlib

matplotlib.use("Agg")  # files only; never needs a display
import matplotlib.pyplot as plt  # noqa: E402
import torch  # noqa: E402
from matplotlib.axes import Axes  # noqa: E402
from matplotlib.patches import Circle  # noqa: E402

from groundstation.experiments.mission_sim import MissionRun, PhaseSpan  # noqa: E402
from groundstation.experiments.plots import save_figure  # noqa: E402
from groundstation.mission import Mission  # noqa: E402
from groundstation.patterns import Pattern, elastic_scale  # noqa: E402

PHASE_COLOURS = ("tab:blue", "tab:orange", "tab:green", "tab:red", "tab:purple", "tab:brown", "tab:pink", "tab:olive")


def _colour(k: int) -> str:
    return PHASE_COLOURS[k % len(PHASE_COLOURS)]


def _placed_pattern(run: MissionRun, span: PhaseSpan, step: int, trial: int) -> Pattern:
    """The phase's pattern as the swarm saw it after `step`: elastically sized to the living, at its centre."""
    agents = run.result.alive.shape[-1]
    living = int(run.result.alive[step + 1, trial].sum())
    pattern = span.pattern if living in (0, agents) else elastic_scale(span.pattern, living, agents)
    return pattern.translated(run.schedule.centres[step + 1].tolist())


def draw_region(ax: Axes, pattern: Pattern, colour: str, resolution: float = 0.05, alpha: float = 0.25) -> None:
    """The pattern's inside (Phi < 0) filled and its boundary drawn, on a grid of `resolution` metres."""
    xmin, ymin, xmax, ymax = pattern.bounds
    pad = 4 * resolution
    nx = max(2, int((xmax - xmin + 2 * pad) / resolution))
    ny = max(2, int((ymax - ymin + 2 * pad) / resolution))
    xs = torch.linspace(xmin - pad, xmax + pad, nx, dtype=torch.float64)
    ys = torch.linspace(ymin - pad, ymax + pad, ny, dtype=torch.float64)
    gy, gx = torch.meshgrid(ys, xs, indexing="ij")
    phi = pattern.sdf(torch.stack((gx, gy), dim=-1)).numpy()
    ax.contourf(gx.numpy(), gy.numpy(), phi, levels=[-1e9, 0.0], colors=[colour], alpha=alpha)
    ax.contour(gx.numpy(), gy.numpy(), phi, levels=[0.0], colors=[colour], linewidths=0.8)


def _draw_obstacles(ax: Axes, mission: Mission, run: MissionRun, step: int | None) -> None:
    for ob in mission.obstacles.static:
        ax.add_patch(Circle(ob.centre, ob.radius, color="0.35", zorder=3))
    if run.world is None or not mission.obstacles.dynamic:
        return
    first = len(mission.obstacles.static)
    for k, ob in enumerate(mission.obstacles.dynamic):
        d = torch.tensor(ob.direction, dtype=torch.float64)
        d = d / d.norm()
        a = torch.tensor(ob.centre, dtype=torch.float64) - ob.amplitude * d
        b = torch.tensor(ob.centre, dtype=torch.float64) + ob.amplitude * d
        ax.plot([a[0], b[0]], [a[1], b[1]], color="0.5", lw=0.8, ls=":", zorder=2)
        if step is not None:
            here = run.world.true_positions(step)[0, first + k].tolist()
            ax.add_patch(Circle(here, ob.radius, color="0.2", zorder=3))


def _trails(ax: Axes, run: MissionRun, trial: int, spans: Sequence[PhaseSpan], lw: float = 0.5, alpha: float = 0.45) -> None:
    pos = run.result.positions[:, trial].numpy()  # [T+1, N, 2]
    alive = run.result.alive[:, trial].numpy()
    for k, span in enumerate(run.schedule.spans):
        if span not in spans:
            continue
        seg = slice(span.first, span.last + 2)
        for i in range(pos.shape[1]):
            keep = alive[seg, i]
            ax.plot(pos[seg, i, 0][keep], pos[seg, i, 1][keep], color=_colour(k), lw=lw, alpha=alpha, zorder=1)


def _snapshot(ax: Axes, run: MissionRun, k: int, trial: int, step: int, label: str | None, size: float) -> None:
    span = run.schedule.spans[k]
    draw_region(ax, _placed_pattern(run, span, step, trial), _colour(k))
    pos = run.result.positions[step + 1, trial]
    alive = run.result.alive[step + 1, trial]
    ax.scatter(pos[alive, 0], pos[alive, 1], s=size, color="black", zorder=4)
    if label:
        xmin, ymin, xmax, ymax = _placed_pattern(run, span, step, trial).bounds
        ax.text((xmin + xmax) / 2, ymax + 0.6, label, ha="center", va="bottom", fontsize=8, color=_colour(k))


def panorama(run: MissionRun, mission: Mission, labels: Sequence[str], path: Path, *, trial: int = 0, title: str = "",
             dot_size: float = 6.0, inches_per_metre: float = 0.15) -> Path:
    """Whole mission: arena, obstacles, the centre's path, every agent's trail (coloured by phase) and
    the formation at the end of each phase with its pattern; labels[k] is written over snapshot k."""
    xmin, ymin, xmax, ymax = mission.arena.box
    width = min(20.0, (xmax - xmin) * inches_per_metre)
    fig, ax = plt.subplots(figsize=(width, max(2.5, width * (ymax - ymin) / (xmax - xmin) + 0.8)))
    ax.add_patch(plt.Rectangle((xmin, ymin), xmax - xmin, ymax - ymin, fill=False, lw=0.8, color="0.4"))
    c = run.schedule.centres.numpy()
    ax.plot(c[:, 0], c[:, 1], color="0.3", lw=0.8, ls="--", zorder=2)
    _draw_obstacles(ax, mission, run, None)
    _trails(ax, run, trial, run.schedule.spans)
    for k, span in enumerate(run.schedule.spans):
        _snapshot(ax, run, k, trial, span.last, labels[k] if k < len(labels) else None, dot_size)
    ax.set_xlim(xmin - 1, xmax + 1)
    ax.set_ylim(ymin - 1, ymax + 1)
    ax.set_aspect("equal")
    ax.set_xlabel("x (m)")
    ax.set_ylabel("y (m)")
    ax.set_title(title, fontsize=10)
    return save_figure(fig, path, dpi=130)


def phase_closeups(run: MissionRun, mission: Mission, labels: Sequence[str], path: Path, *, trial: int = 0, half_width: float = 25.0,
                   tail_steps: int = 30, columns: int = 4) -> Path:
    """One panel per phase, centred on the pattern at the phase's end: the last `tail_steps` of every trail,
    the pattern, the agents and the obstacles where they are then."""
    spans = run.schedule.spans
    rows = (len(spans) + columns - 1) // columns
    fig, axes = plt.subplots(rows, columns, figsize=(4 * columns, 4 * rows), squeeze=False)
    pos = run.result.positions[:, trial].numpy()
    alive = run.result.alive[:, trial].numpy()
    for k, span in enumerate(spans):
        ax = axes[k // columns][k % columns]
        step = span.last
        _draw_obstacles(ax, mission, run, step + 1)
        seg = slice(max(0, step + 1 - tail_steps), step + 2)
        for i in range(pos.shape[1]):
            keep = alive[seg, i]
            ax.plot(pos[seg, i, 0][keep], pos[seg, i, 1][keep], color=_colour(k), lw=0.8, alpha=0.7)
        _snapshot(ax, run, k, trial, step, None, 12.0)
        cx, cy = run.schedule.centres[step + 1].tolist()
        ax.set_xlim(cx - half_width, cx + half_width)
        ax.set_ylim(cy - half_width, cy + half_width)
        ax.set_aspect("equal")
        ax.set_title(f"({chr(ord('a') + k)}) {labels[k] if k < len(labels) else span.name}", fontsize=9)
        ax.tick_params(labelsize=7)
    for k in range(len(spans), rows * columns):
        axes[k // columns][k % columns].axis("off")
    return save_figure(fig, path, dpi=130)


def series(run: MissionRun, panels: Sequence[tuple[str, dict[str, torch.Tensor], dict[str, float]]], path: Path, dt: float) -> Path:
    """Stacked time series: panels of (y label, {name: values [T]}, {limit name: value}), phase boundaries marked."""
    fig, axes = plt.subplots(len(panels), 1, figsize=(11, 2.3 * len(panels)), sharex=True, squeeze=False)
    for ax, (ylabel, curves, limits) in zip(axes[:, 0], panels):
        for name, values in curves.items():
            t = torch.arange(1, values.shape[0] + 1) * dt
            ax.plot(t, values, lw=1.0, label=name)
        for name, value in limits.items():
            ax.axhline(value, color="black", ls="--", lw=0.8)
            ax.text(0.0, value, f" {name}", va="bottom", fontsize=7)
        for k, span in enumerate(run.schedule.spans):
            ax.axvspan(span.first * dt, (span.last + 1) * dt, color=_colour(k), alpha=0.08)
        ax.set_ylabel(ylabel, fontsize=8)
        ax.legend(fontsize=7, loc="lower right")
        ax.tick_params(labelsize=7)
    axes[-1, 0].set_xlabel("time (s)")
    return save_figure(fig, path, dpi=130)
