"""The numbers behind the dashboard's drawings: pattern outline, uncertainty ellipses, neighbour links
and unoccupied cells. numpy / torch in, numpy out; no rerun, no bus. Where a group's pattern sits
at a mission time is groundstation.runtime.formation's (region_at), the planners' and sequencer's own.

Units: metres, seconds, m^2 for covariances. Positions are [..., 2] (x, y) or [..., 3] (x, y, z).
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from functools import lru_cache

import contourpy
import numpy as np
import torch

from groundstation.bus.payloads import DroneState, GroupPattern, ObstacleTrack, Plan
from groundstation.patterns import Pattern
from groundstation.planner.unoccupied import unoccupied_grid
from groundstation.prediction import TrackerConfig
from groundstation.prediction.constant_velocity import cv_process_noise, cv_transition
from groundstation.runtime.formation import base_pattern, centre_at
from groundstation.runtime.worker_core import Predictor, mocap_predictions, ranked_neighbours, rolled_plans

OUTLINE_CELLS = 160  # grid cells across a pattern's larger side when its outline is traced
ELLIPSE_SEGMENTS = 32


@lru_cache(maxsize=32)
def _outline(pattern: Pattern) -> tuple[np.ndarray, ...]:
    xmin, ymin, xmax, ymax = pattern.bounds
    step = max(max(xmax - xmin, ymax - ymin) / OUTLINE_CELLS, 1e-3)
    xs = np.arange(xmin - 2 * step, xmax + 3 * step, step)
    ys = np.arange(ymin - 2 * step, ymax + 3 * step, step)
    gx, gy = np.meshgrid(xs, ys)
    with torch.no_grad():
        phi = pattern.sdf(torch.as_tensor(np.stack((gx, gy), axis=-1), dtype=torch.float64)).numpy()
    lines = contourpy.contour_generator(x=xs, y=ys, z=phi).lines(0.0)
    return tuple(np.asarray(line, dtype=np.float64) for line in lines if len(line) >= 2)


def outline(pattern: Pattern) -> list[np.ndarray]:
    """The boundary Phi = 0 of a pattern (paper eq:sdf_def) as polylines [K, 2] m, traced with contourpy
    on a grid of OUTLINE_CELLS cells across the pattern's bounds. Cached per pattern."""
    return [line.copy() for line in _outline(pattern)]


def placed_outline(group: GroupPattern, t_s: float) -> list[np.ndarray]:
    """outline() of the group's region at mission time t_s (groundstation.runtime.formation.region_at:
    the base pattern scaled by s = sqrt(N / N_ref), placed at centre_at(t_s)), traced once per base
    pattern and moved by that similarity, so that a moving pattern costs no new contour per frame."""
    centre = np.asarray(centre_at(group, t_s))
    return [line * group.scale + centre for line in _outline(base_pattern(group))]


def ellipse(mean: np.ndarray, cov: np.ndarray, *, sigmas: float = 2.0, pad: float = 0.0,
            segments: int = ELLIPSE_SEGMENTS) -> np.ndarray:
    """Closed outline [segments + 1, 2] m of {x : (x - mean)^T cov^-1 (x - mean) = sigmas^2}, grown by
    `pad` m along each principal axis (a body radius). mean [2] m, cov [2, 2] m^2."""
    values, vectors = np.linalg.eigh(np.asarray(cov, dtype=np.float64))
    half_axes = pad + sigmas * np.sqrt(np.clip(values, 0.0, None))
    angle = np.linspace(0.0, 2 * math.pi, segments + 1)
    unit = np.stack((np.cos(angle), np.sin(angle)), axis=-1)  # [S+1, 2]
    return np.asarray(mean, dtype=np.float64) + (unit * half_axes) @ vectors.T


def predict_tracks(tracks: tuple[ObstacleTrack, ...], steps: int, dt_s: float,
                   acceleration_std: float = TrackerConfig.acceleration_std) -> tuple[np.ndarray, np.ndarray]:
    """Each track predicted over the planner's horizon with the constant-velocity model the planners use
    (groundstation.prediction, paper eq:ukf_obstacle): means [J, steps+1, 2] m and covariances
    [J, steps+1, 2, 2] m^2, index 0 the track as received.

    The model is linear, so the UKF's prediction equals the Kalman one, x' = F x, P' = F P F^T + Q
    (shared/API-NOTES.md: to 1e-15 with filterpy 2.0); computed that way, in numpy, it costs the
    dashboard microseconds per frame instead of a Cholesky per sigma-point set.
    """
    if not tracks:
        return np.zeros((0, steps + 1, 2)), np.zeros((0, steps + 1, 2, 2))
    f = cv_transition(dt_s, dtype=torch.float64, device="cpu").numpy()
    q = cv_process_noise(dt_s, acceleration_std, dtype=torch.float64, device="cpu").numpy()
    x = np.stack([np.concatenate((t.position, t.velocity)) for t in tracks])  # [J, 4]
    p = np.stack([t.covariance for t in tracks])  # [J, 4, 4]
    means, covs = [x[:, :2]], [p[:, :2, :2]]
    for _ in range(steps):
        x = x @ f.T
        p = f @ p @ f.T + q
        means.append(x[:, :2])
        covs.append(p[:, :2, :2])
    return np.stack(means, axis=1), np.stack(covs, axis=1)


def neighbour_pairs(states: Sequence[DroneState], groups: Sequence[str], plans: Sequence[Plan | None], t_s: float,
                    predictor: Predictor, share_plans: Mapping[str, bool]) -> list[tuple[int, int]]:
    """Pairs (i, j), i < j, of drones of one group where j is one of i's neighbours or the other way round:
    who enters whose pairwise terms in the planner at mission time t_s, by the workers' own rule
    (runtime.worker_core.ranked_neighbours, with predictor.cfg's sensing_radius and max_neighbours) on the paths
    they predict: a drone's plan (plans[i], the one shared before t_s) rolled forward to t_s where it is still in
    use and its group shares plans, else its state's constant-velocity prediction (held where tracking is lost)."""
    names = [s.drone for s in states]
    mocap = mocap_predictions(dict(zip(names, states)), t_s, predictor)
    shared = {d: p for d, p, g in zip(names, plans, groups) if p is not None and share_plans.get(g, True)}
    rolled = rolled_plans(shared, t_s, predictor)
    predicted = {d: rolled.get(d) or mocap.get(d) for d in names}
    now = np.array([s.position[:2] for s in states], dtype=np.float64).reshape(-1, 2)
    index = {d: i for i, d in enumerate(names)}
    pairs: set[tuple[int, int]] = set()
    for group in dict.fromkeys(groups):
        members = [d for d, g in zip(names, groups) if g == group]
        ranked = ranked_neighbours(members, now[[index[d] for d in members]], predicted, predictor.cfg)
        pairs.update(tuple(sorted((index[d], index[n]))) for d, row in ranked.items() for n in row)
    return sorted(pairs)


def unoccupied_cells(pattern: Pattern, occupants: np.ndarray, r_occupy: float, spacing: float) -> np.ndarray:
    """The planner's unoccupied cells (ComputeUnoccupiedRegions, paper eq:attraction): grid nodes at
    `spacing` m inside the pattern and farther than r_occupy m from every occupant. occupants [M, 2] m
    -> [K, 2] m. Computed with groundstation.planner.unoccupied, the planner's own code."""
    occ = torch.as_tensor(np.asarray(occupants, dtype=np.float64).reshape(-1, 2)).unsqueeze(0)
    with torch.no_grad():
        grid = unoccupied_grid(pattern, occ, None, r_occupy, spacing, margin=0.0)
        return grid.points[grid.unoccupied[0].reshape(-1)].numpy()
