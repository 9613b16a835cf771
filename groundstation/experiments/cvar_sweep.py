"""Experiment 4: CVaR sensitivity (paper Table "The Impact of alpha", heat maps of survival, energy, utilisation).

Every (alpha, dynamic obstacle count) cell is the Dynamic scenario of Experiment 3 with that many
dynamic obstacles, flown by CVaR-MPPI at that alpha, all its trials in one batch.

Composite score (paper: S = w_s s_bar + w_e e_bar). The paper does not spell out the
normalisation; min-max over the 25 cells reproduces its table: for each cell
s = (S - S_min) / (S_max - S_min) and e = (E_max - E) / (E_max - E_min), with the extremes taken
over the whole grid, and s_bar, e_bar their means over the obstacle counts of one alpha. Fitted to
the paper's rows this gives S_min = 92.2 %, S_max ~ 99.1 %, E_min ~ 97 J, E_max ~ 280 J and
matches its composite scores to about 0.02.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from pathlib import Path
from typing import Any

from groundstation.experiments.collision import CollisionProtocol, collision_metrics, planner_config, run_cell
from groundstation.experiments.results import markdown_table, number, percent

ALPHAS = (0.1, 0.3, 0.5, 0.7, 0.9)
OBSTACLES = (15, 20, 25, 30, 35)
WEIGHTS = ((0.5, 0.5), (0.7, 0.3), (0.9, 0.1))  # safety : efficiency

# paper Table "The Impact of alpha": average / minimum survival over the obstacle counts, average energy (J),
# composite scores at 50:50, 70:30, 90:10
PAPER_ALPHA: list[dict[str, Any]] = [
    {"alpha": a, "survival_mean": s, "energy_j": e, "survival_min": m, "composite_50_50": c1, "composite_70_30": c2, "composite_90_10": c3}
    for a, s, e, m, c1, c2, c3 in [
        (0.1, 0.948, 136.0, 0.922, 0.582, 0.500, 0.418),
        (0.3, 0.960, 150.0, 0.922, 0.623, 0.589, 0.554),
        (0.5, 0.965, 165.0, 0.926, 0.620, 0.616, 0.613),
        (0.7, 0.974, 187.0, 0.944, 0.629, 0.677, 0.725),
        (0.9, 0.976, 232.0, 0.950, 0.514, 0.615, 0.715),
    ]
]


def run_sweep(
    protocol: CollisionProtocol,
    alphas: Sequence[float] = ALPHAS,
    obstacles: Sequence[int] = OBSTACLES,
    *,
    on_step: Callable[[str, int], None] | None = None,
) -> list[dict[str, Any]]:
    """One row per cell: alpha, dynamic_obstacles and Experiment 3's metrics."""
    rows = []
    for alpha in alphas:
        for count in obstacles:
            label = f"alpha {alpha} / {count} obstacles"
            tick = None if on_step is None else (lambda t, label=label: on_step(label, t))
            result, _ = run_cell("dynamic", "cvar", protocol, alpha=alpha, dynamic_obstacles=count, on_step=tick)
            cfg = planner_config("cvar", protocol, alpha=alpha)
            rows.append({"scenario": "dynamic", "method": "cvar", "alpha": alpha, "dynamic_obstacles": count, "trials": protocol.trials,
                         **collision_metrics(result, cfg.dt, cfg.dynamics.control_scale[0])})
    return rows


def composite_table(rows: Sequence[dict[str, Any]], weights: Sequence[tuple[float, float]] = WEIGHTS) -> list[dict[str, Any]]:
    """Per alpha: mean / min survival, mean energy and the composite scores (module docstring)."""
    s_lo, s_hi = min(r["survival_mean"] for r in rows), max(r["survival_mean"] for r in rows)
    e_lo, e_hi = min(r["energy_j"] for r in rows), max(r["energy_j"] for r in rows)

    def unit(v: float, lo: float, hi: float) -> float:
        return (v - lo) / (hi - lo) if hi > lo else 1.0

    out = []
    for alpha in sorted({r["alpha"] for r in rows}):
        cells = [r for r in rows if r["alpha"] == alpha]
        s_bar = sum(unit(r["survival_mean"], s_lo, s_hi) for r in cells) / len(cells)
        e_bar = sum(1.0 - unit(r["energy_j"], e_lo, e_hi) for r in cells) / len(cells)
        entry = {
            "alpha": alpha,
            "survival_mean": sum(r["survival_mean"] for r in cells) / len(cells),
            "survival_min": min(r["survival_mean"] for r in cells),
            "energy_j": sum(r["energy_j"] for r in cells) / len(cells),
            "utilisation": sum(r["utilisation"] for r in cells) / len(cells),
            "survival_score": s_bar,
            "efficiency_score": e_bar,
        }
        for ws, we in weights:
            entry[f"composite_{round(100 * ws)}_{round(100 * we)}"] = ws * s_bar + we * e_bar
        out.append(entry)
    return out


def heat_maps(rows: Sequence[dict[str, Any]], out_dir: Path) -> list[Path]:
    """survival, energy and utilisation heat maps (alpha x dynamic obstacles) as PNGs -> their paths."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    import numpy as np

    alphas = sorted({r["alpha"] for r in rows})
    counts = sorted({r["dynamic_obstacles"] for r in rows})
    out_dir.mkdir(parents=True, exist_ok=True)
    paths = []
    for key, title, scale, fmt, cmap in (
        ("survival_mean", "Survival (%)", 100.0, "{:.1f}", "Greens"),
        ("energy_j", "Control energy (J)", 1.0, "{:.0f}", "Oranges"),
        ("utilisation", "Control utilisation (%)", 100.0, "{:.1f}", "Blues"),
    ):
        grid = np.full((len(alphas), len(counts)), np.nan)
        for r in rows:
            grid[alphas.index(r["alpha"]), counts.index(r["dynamic_obstacles"])] = scale * r[key]
        fig, ax = plt.subplots(figsize=(5.2, 4.2), dpi=120)
        im = ax.imshow(grid, cmap=cmap, origin="lower", aspect="auto")
        ax.set_xticks(range(len(counts)), [str(c) for c in counts])
        ax.set_yticks(range(len(alphas)), [f"{a:g}" for a in alphas])
        ax.set_xlabel("dynamic obstacles")
        ax.set_ylabel("CVaR alpha")
        ax.set_title(title)
        lo, hi = np.nanmin(grid), np.nanmax(grid)
        for i in range(len(alphas)):
            for j in range(len(counts)):
                if np.isfinite(grid[i, j]):
                    dark = hi > lo and (grid[i, j] - lo) / (hi - lo) > 0.6
                    ax.text(j, i, fmt.format(grid[i, j]), ha="center", va="center", fontsize=8, color="white" if dark else "black")
        fig.colorbar(im, ax=ax)
        fig.tight_layout()
        path = out_dir / f"cvar_{key.split('_')[0]}.png"
        fig.savefig(path)
        plt.close(fig)
        paths.append(path)
    return paths


def sweep_markdown(rows: Sequence[dict[str, Any]], table: Sequence[dict[str, Any]], command: str,
                   protocol: dict[str, Any]) -> str:
    """protocol: the results file's record (CollisionProtocol.describe)."""
    paper = {p["alpha"]: p for p in PAPER_ALPHA}
    cell_rows = [[number(r["alpha"], 1), str(r["dynamic_obstacles"]), percent(r["survival_mean"], r["survival_std"]),
                  number(r["energy_j"], 1), percent(r["utilisation"]), number(r["margin_m"], 2)] for r in rows]
    summary = []
    for t in table:
        p = paper.get(t["alpha"], {})
        summary.append([
            number(t["alpha"], 1),
            f"{percent(t['survival_mean'])} ({percent(p.get('survival_mean'))})",
            f"{number(t['energy_j'], 1)} ({number(p.get('energy_j'), 0)})",
            f"{percent(t['survival_min'])} ({percent(p.get('survival_min'))})",
            *(f"{number(t[k], 3)} ({number(p.get(k), 3)})" for k in ("composite_50_50", "composite_70_30", "composite_90_10")),
        ])
    return "\n".join([
        "# CVaR sensitivity (Experiment 4)",
        "",
        f"Command: `{command}`",
        "",
        f"Dynamic scenario, {protocol['agents']} agents, {protocol['trials']} trials per cell, "
        f"K = {protocol['samples']}, H = {protocol['horizon']}, N_s = {protocol['cvar_samples']} CVaR samples, "
        f"{protocol['steps']} steps of {protocol['dt']} s.",
        "",
        "Per alpha, paper in brackets (composite: min-max normalised over the grid, see groundstation/experiments/cvar_sweep.py):",
        "",
        markdown_table(["alpha", "avg survival %", "avg energy (J)", "min survival %", "50:50", "70:30", "90:10"], summary),
        "",
        "Per cell:",
        "",
        markdown_table(["alpha", "dynamic obstacles", "survival %", "energy (J)", "utilisation %", "margin (m)"], cell_rows),
    ])
