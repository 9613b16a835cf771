"""Pictures of the benchmark runs: final positions over the pattern, coverage over time (matplotlib, PNG)."""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path

import matplotlib

matplotlib.use("Agg")  # files only; never needs a display
import matplotlib.pyplot as plt  # noqa: E402
import torch  # noqa: E402
from matplotlib.axes import Axes  # noqa: E402
from matplotlib.patches import Circle  # noqa: E402

from groundstation.experiments.batch_sim import SimResult  # noqa: E402
from groundstation.patterns import Pattern, elastic_scale  # noqa: E402

METHOD_COLOURS = {"attraction": "tab:blue", "repulsion": "tab:orange", "baseline": "tab:green"}


def draw_pattern(ax: Axes, pattern: Pattern, extent: float = 6.0) -> None:
    """The pattern's inside (Phi < 0) shaded over [-extent, extent]^2 metres."""
    xs = torch.linspace(-extent, extent, 241, dtype=torch.float64)
    gy, gx = torch.meshgrid(xs, xs, indexing="ij")
    phi = pattern.sdf(torch.stack((gx, gy), dim=-1))
    ax.contourf(gx.numpy(), gy.numpy(), phi.numpy(), levels=[-1e9, 0], colors=["#dfe8f5"])
    ax.contour(gx.numpy(), gy.numpy(), phi.numpy(), levels=[0], colors=["#6c8ebf"], linewidths=1)
    ax.set_aspect("equal")
    ax.set_xlim(-extent, extent)
    ax.set_ylim(-extent, extent)


def draw_agents(ax: Axes, positions: torch.Tensor, alive: torch.Tensor, radius: float, colour: str = "tab:blue") -> None:
    """Living agents as discs of their body radius; positions [N, 2], alive [N]."""
    for p in positions[alive]:
        ax.add_patch(Circle((float(p[0]), float(p[1])), radius, color=colour, alpha=0.85, linewidth=0))


def formation_figure(result: SimResult, pattern: Pattern, trial: int, title: str, path: Path, agent_radius: float = 0.2) -> Path:
    """Final positions of one trial over the pattern (left) and coverage over time (right) -> the PNG's path."""
    fig, (left, right) = plt.subplots(1, 2, figsize=(10, 4.6), gridspec_kw={"width_ratios": [1, 1.25]})
    draw_pattern(left, pattern)
    draw_agents(left, result.positions[-1, trial], result.alive[-1, trial], agent_radius)
    left.set_title(f"{title}: final positions (trial {trial})")
    steps = torch.arange(1, result.coverage.shape[0] + 1)
    for b in range(result.coverage.shape[1]):
        right.plot(steps, result.coverage[:, b], color="0.75", linewidth=0.8)
    right.plot(steps, result.coverage[:, trial], color="tab:blue", linewidth=2, label=f"coverage, trial {trial}")
    right.plot(steps, result.uniformity[:, trial], color="tab:red", linewidth=1.2, label=f"uniformity, trial {trial}")
    right.set_xlabel("step (0.1 s)")
    right.set_ylim(0, 1.02)
    right.grid(alpha=0.3)
    right.legend(loc="lower right")
    right.set_title("coverage over time (grey: other trials)")
    return save_figure(fig, path)


def formation_overview(runs: dict[tuple[str, str], SimResult], patterns: dict[str, Pattern], methods: Sequence[str],
                       trial: int, path: Path, agent_radius: float = 0.2) -> Path:
    """Final positions of one trial for every pattern (columns) and method (rows)."""
    names = list(patterns)
    fig, axes = plt.subplots(len(methods), len(names), figsize=(3.2 * len(names), 3.3 * len(methods)), squeeze=False)
    for r, method in enumerate(methods):
        for c, name in enumerate(names):
            ax = axes[r][c]
            draw_pattern(ax, patterns[name], extent=4.5)
            res = runs[(name, method)]
            draw_agents(ax, res.positions[-1, trial], res.alive[-1, trial], agent_radius, METHOD_COLOURS.get(method, "tab:blue"))
            ax.set_title(f"{name} / {method}: {100 * float(res.coverage[-1, trial]):.1f}%", fontsize=10)
            ax.set_xticks([])
            ax.set_yticks([])
    return save_figure(fig, path)


def coverage_overview(runs: dict[tuple[str, str], SimResult], patterns: Sequence[str], methods: Sequence[str], path: Path) -> Path:
    """Mean coverage over trials against time, one panel per pattern, one line per method."""
    fig, axes = plt.subplots(1, len(patterns), figsize=(3.4 * len(patterns), 3.2), squeeze=False, sharey=True)
    for c, name in enumerate(patterns):
        ax = axes[0][c]
        for method in methods:
            cov = runs[(name, method)].coverage
            ax.plot(torch.arange(1, cov.shape[0] + 1), cov.mean(dim=1), label=method, color=METHOD_COLOURS.get(method))
        ax.set_title(name)
        ax.set_xlabel("step")
        ax.grid(alpha=0.3)
        ax.set_ylim(0, 1.02)
    axes[0][0].set_ylabel("coverage (mean of trials)")
    axes[0][-1].legend(loc="lower right")
    return save_figure(fig, path)


def healing_figure(result: SimResult, pattern: Pattern, losses: Sequence[float], trials: int, loss_step: int,
                   method: str, path: Path, agent_radius: float = 0.2) -> Path:
    """For trial 0 of each loss level: positions before the loss (removed agents crossed) and at the end over the
    shrunk pattern; right: mean coverage per loss level over time."""
    fig, axes = plt.subplots(2, len(losses) + 1, figsize=(3.4 * (len(losses) + 1), 6.6), squeeze=False)
    n = result.alive.shape[-1]
    for level, loss in enumerate(losses):
        b = level * trials
        before, after = result.positions[loss_step, b], result.positions[-1, b]
        alive_before, alive_after = result.alive[loss_step, b], result.alive[-1, b]
        top, bottom = axes[0][level], axes[1][level]
        draw_pattern(top, pattern, extent=4.5)
        draw_agents(top, before, alive_before, agent_radius)
        removed = alive_before & ~result.alive[loss_step + 1, b]
        top.scatter(before[removed, 0], before[removed, 1], marker="x", color="tab:red", s=40, zorder=3)
        top.set_title(f"{100 * loss:.0f}% loss: at step {loss_step}", fontsize=10)
        shrunk = elastic_scale(pattern, int(alive_after.sum()), n)
        draw_pattern(bottom, shrunk, extent=4.5)
        draw_agents(bottom, after, alive_after, agent_radius)
        bottom.set_title(f"final: {100 * float(result.coverage[-1, b]):.1f}% coverage", fontsize=10)
        for ax in (top, bottom):
            ax.set_xticks([])
            ax.set_yticks([])
    gs = axes[0][-1].get_gridspec()
    for ax in (axes[0][-1], axes[1][-1]):
        ax.remove()
    curve = fig.add_subplot(gs[:, -1])
    steps = torch.arange(1, result.coverage.shape[0] + 1)
    for level, loss in enumerate(losses):
        cov = result.coverage[:, level * trials:(level + 1) * trials].mean(dim=1)
        curve.plot(steps, cov, label=f"{100 * loss:.0f}% loss")
    curve.axvline(loss_step, color="0.5", linestyle="--", linewidth=1)
    curve.set_ylim(0, 1.02)
    curve.grid(alpha=0.3)
    curve.set_xlabel("step (0.1 s)")
    curve.set_title(f"{method}: mean coverage")
    curve.legend(loc="lower right")
    return save_figure(fig, path)


def save_figure(fig: plt.Figure, path: Path, dpi: int = 110) -> Path:
    """Lay out, write and close `fig` as the PNG `path` (its folder made if needed); returns path."""
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.tight_layout()
    fig.savefig(path, dpi=dpi)
    plt.close(fig)
    return path
