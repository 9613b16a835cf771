"""One trial of the batch simulator (groundstation.experiments) as a dashboard recording.

    result = simulate(...)                                             # SimResult, B trials
    b = 3
    log_batch_trial("trial3.rrd", result.positions[:, b], result.alive[:, b], pattern, dt=0.1,
                    metrics={"coverage": result.coverage[:, b], "uniformity": result.uniformity[:, b],
                             "pattern_score": result.pattern_score[:, b], "min_separation": result.min_separation[:, b]})

The recording uses the live dashboard's entity paths, colours and blueprint, so it opens the same way.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

import numpy as np
import rerun as rr

from groundstation.bus.keys import DEFAULT_GROUP
from groundstation.dashboard import geometry, scene
from groundstation.dashboard.blueprint import build_blueprint
from groundstation.dashboard.recorder import set_sim_time
from groundstation.dashboard.settings import DrawSettings
from groundstation.patterns import Pattern

# metric name -> entity path, for the names the batch simulator reports; any other name goes to telemetry/batch/<name>
_METRIC_PATHS = {
    **{m: scene.formation_path(DEFAULT_GROUP, m) for m in scene.FORMATION_METRICS},
    "min_separation": scene.MIN_SEPARATION,
}


def _numpy(x: Any) -> np.ndarray:
    if hasattr(x, "detach"):  # a torch tensor, on any device
        x = x.detach().cpu().numpy()
    return np.asarray(x)


def log_batch_trial(rrd_path: str | Path, positions: Any, alive: Any, pattern: Pattern | Sequence[Pattern], dt: float,
                    metrics: Mapping[str, Any] | None = None, names: Sequence[str] | None = None, *,
                    flight_height: float = 1.0, agent_radius: float = 0.2, arena: tuple[float, float, float, float] | None = None,
                    recording_id: str | None = None) -> Path:
    """Write one trial to `rrd_path` and return the path.

    positions [T, N, 2] m and alive [T, N] bool (numpy or torch, any device), step k at sim_time k * dt s;
    dead agents stay where they vanished, drawn as "killed". pattern: one Pattern, or one per step
    (elastic sizing) of length T. metrics: name -> [L] series, L <= T, aligned to the last L steps
    (SimResult's metrics are taken after each move, i.e. against positions[1:]); coverage, uniformity,
    pattern_score and min_separation land in the live dashboard's plots, other names under telemetry/batch/.
    names: agent names (default a0, a1, ...). arena (xmin, ymin, xmax, ymax) m frames the views; default:
    the box around every position and the pattern, with 0.5 m margin.
    """
    pos = _numpy(positions).astype(np.float64)
    live = _numpy(alive).astype(bool)
    if pos.ndim != 3 or pos.shape[-1] != 2:
        raise ValueError(f"positions: expected [T, N, 2], found shape {pos.shape}")
    steps, agents = pos.shape[:2]
    if live.shape != (steps, agents):
        raise ValueError(f"alive: expected shape {(steps, agents)} like positions, found {live.shape}")
    patterns = [pattern] * steps if isinstance(pattern, Pattern) else list(pattern)
    if len(patterns) != steps:
        raise ValueError(f"pattern: expected one Pattern or {steps} (one per step), found {len(patterns)}")
    names = list(names) if names is not None else [f"a{i}" for i in range(agents)]
    if len(names) != agents:
        raise ValueError(f"names: expected {agents} names, found {len(names)}")
    series = {name: _numpy(values).astype(np.float64).reshape(-1) for name, values in (metrics or {}).items()}
    for name, values in series.items():
        if len(values) > steps:
            raise ValueError(f"metrics[{name!r}]: expected at most {steps} values, found {len(values)}")

    if arena is None:
        boxes = np.array([p.bounds for p in {id(p): p for p in patterns}.values()])
        lo = np.minimum(pos.reshape(-1, 2).min(0), boxes[:, :2].min(0)) - 0.5
        hi = np.maximum(pos.reshape(-1, 2).max(0), boxes[:, 2:].max(0)) + 0.5
        arena = (float(lo[0]), float(lo[1]), float(hi[0]), float(hi[1]))
    settings = DrawSettings(arena=arena, flight_height=flight_height, agent_radius=agent_radius, refresh_s=dt)

    path = Path(rrd_path)
    path.parent.mkdir(parents=True, exist_ok=True)
    rec = rr.RecordingStream("groundstation", recording_id=recording_id, make_default=False, make_thread_default=False)
    rec.save(path, default_blueprint=build_blueprint(settings))
    rec.log(scene.WORLD, rr.ViewCoordinates.RIGHT_HAND_Z_UP, static=True)
    for entity, strips in scene.arena_outline(arena, 0.0, flight_height + 0.5):
        rec.log(entity, strips, static=True)
    for name in series:
        rec.log(_METRIC_PATHS.get(name, f"telemetry/batch/{scene.slug(name)}"), rr.SeriesLines(names=name), static=True)
    rec.log(scene.AGENTS_ALIVE, rr.SeriesLines(names="agents alive"), static=True)

    drawn: Pattern | None = None
    for k in range(steps):
        set_sim_time(rec, k * dt)
        if patterns[k] is not drawn:
            rec.log(f"{scene.pattern_path(DEFAULT_GROUP)}/boundary",
                    scene.pattern_outline(geometry.outline(patterns[k]), flight_height))
            drawn = patterns[k]
        for i, name in enumerate(names):
            rec.log(scene.drone_path(name), scene.drone_point(name, (*pos[k, i], flight_height),
                                                              "flying" if live[k, i] else "killed", agent_radius))
        rec.log(scene.AGENTS_ALIVE, rr.Scalars(float(live[k].sum())))
        for name, values in series.items():
            j = k - (steps - len(values))
            if j >= 0 and np.isfinite(values[j]):
                rec.log(_METRIC_PATHS.get(name, f"telemetry/batch/{scene.slug(name)}"), rr.Scalars(float(values[j])))
    rec.flush(timeout_sec=10.0)
    rec.disconnect()
    return path
