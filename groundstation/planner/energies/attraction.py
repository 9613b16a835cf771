"""Unoccupied-region attraction (paper eq:attraction, eq:psi_attract).

psi_attract = gamma_a |a_i|, a_i = S1(p) / S0(p) - p the Gaussian mean shift of p towards the
unoccupied inside grid points (groundstation.planner.unoccupied). The unoccupied set is computed
once per cycle from the swarm's current positions (the planned agent included), as in Algorithm 1.
With `attraction.method = "field"` the sums come from a per-cycle grid field (bilinear), with
"exact" from every unoccupied point at every rollout state.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

import torch
from torch import Tensor

from groundstation.planner.context import PlanningContext
from groundstation.planner.rollout import Rollout
from groundstation.planner.unoccupied import MeanShiftField, UnoccupiedGrid, exact_centroid, unoccupied_grid

if TYPE_CHECKING:
    from groundstation.planner.config import PlannerConfig

FIELD_MARGIN_BANDWIDTHS = 4.0  # the field extends 4 h beyond the pattern, where the centroid is nearly constant


def _grid(positions: Tensor, context: PlanningContext, cfg: PlannerConfig) -> UnoccupiedGrid:
    g = cfg.attraction
    return unoccupied_grid(
        context.pattern,
        context.occupants.to(positions),
        context.occupant_valid,
        g.r_occupy,
        g.grid_spacing,
        FIELD_MARGIN_BANDWIDTHS * g.bandwidth,
    )


def mean_shift(positions: Tensor, context: PlanningContext, cfg: PlannerConfig) -> tuple[Tensor, Tensor]:
    """a(p) at positions [B, ..., 2] -> (a [B, ..., 2] metres, has_points [B, ...] bool; a = 0 where False)."""
    grid = _grid(positions, context, cfg)
    if cfg.attraction.method == "field":
        centroid, has = MeanShiftField.build(grid, cfg.attraction.bandwidth).centroid(positions)
    else:
        flat = positions.reshape(positions.shape[0], -1, 2)
        centroid, has = exact_centroid(grid, flat, cfg.attraction.bandwidth)
        centroid, has = centroid.reshape(positions.shape), has.reshape(positions.shape[:-1])
    return centroid - positions, has


def energy(rollout: Rollout, context: PlanningContext, cfg: PlannerConfig) -> Tensor:
    """Rollout positions at steps 1..H -> attraction energy [B, N, K, H]; zero where nothing is unoccupied."""
    p = context.in_pattern_frame(rollout.step_positions)  # [B, N, H, K, 2]
    if cfg.attraction.method == "exact":
        a, has = mean_shift(p, context, cfg)
        return (cfg.attraction.gain * torch.hypot(a[..., 0], a[..., 1]) * has).transpose(2, 3)
    field = MeanShiftField.build(_grid(p, context, cfg), cfg.attraction.bandwidth)
    cx, cy = field.centroid_xy(p)
    gain = cfg.attraction.gain * field.problem_has_points().to(p.dtype).reshape(-1, 1, 1, 1)
    return (torch.hypot(cx - p[..., 0], cy - p[..., 1]) * gain).transpose(2, 3)
