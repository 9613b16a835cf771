"""A pattern's signed distance sampled once on a grid and interpolated (a speed-up of eq:psi_boundary).

Evaluating an exact polygon or stroke SDF at every rollout state costs O(edges) per state
(a star: ~0.7 us per state on 2 cores, 3 s for a 10-trial batch); sampling Phi once on a
0.05 m grid and reading it bilinearly costs the same for every shape. The error is zero
where Phi is linear (along straight edges) and at most about spacing / 2 at corners and
on the medial axis. Beyond the grid, Phi(p) ~ Phi(q) + |p - q| with q the nearest grid
point (exact far away from the pattern, and an upper bound everywhere).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import torch
import torch.nn.functional as F
from torch import Tensor

from groundstation.planner.context import PatternBatch, Region, sdf_per_problem


@dataclass(frozen=True)
class SampledPattern:
    """Phi at grid nodes, values [P, 1, Gy, Gx] with P = B problems (a PatternBatch) or 1 (one pattern for all).

    sdf(p [B, ..., 2]) -> [B, ...] metres; bounds as the sampled pattern's.
    """

    values: Tensor
    x0: float
    y0: float
    spacing: float
    bounds: tuple[float, float, float, float]

    @staticmethod
    def sample(region: Region, spacing: float, margin: float, *, device: torch.device, dtype: torch.dtype) -> SampledPattern:
        """Sample `region` on nodes that are multiples of `spacing` over its bounds grown by `margin` metres."""
        xmin, ymin, xmax, ymax = region.bounds
        ix0, ix1 = math.floor((xmin - margin) / spacing), math.ceil((xmax + margin) / spacing)
        iy0, iy1 = math.floor((ymin - margin) / spacing), math.ceil((ymax + margin) / spacing)
        xs = torch.arange(ix0, ix1 + 1, device=device, dtype=torch.float64) * spacing
        ys = torch.arange(iy0, iy1 + 1, device=device, dtype=torch.float64) * spacing
        gy, gx = torch.meshgrid(ys, xs, indexing="ij")
        nodes = torch.stack((gx, gy), dim=-1)
        problems = len(region.patterns) if isinstance(region, PatternBatch) else 1
        values = sdf_per_problem(region, nodes, problems).to(dtype).unsqueeze(1)
        return SampledPattern(values=values, x0=ix0 * spacing, y0=iy0 * spacing, spacing=spacing, bounds=region.bounds)

    @property
    def problems(self) -> int:
        """How many problems have their own pattern (1: one pattern broadcast over all)."""
        return self.values.shape[0]

    def sdf(self, p: Tensor) -> Tensor:
        gy, gx = self.values.shape[-2:]
        half = torch.tensor(((gx - 1) * self.spacing / 2, (gy - 1) * self.spacing / 2), dtype=p.dtype, device=p.device)
        mid = torch.tensor((self.x0, self.y0), dtype=p.dtype, device=p.device) + half
        # grid_sample's coordinates: -1 and +1 are the first and last node (align_corners=True)
        norm = torch.addcmul(-mid / half, p, 1 / half)
        beyond = norm.abs().sub_(1).clamp_min_(0.0).mul_(half)  # distance past the grid on each axis (m)
        inside = F.grid_sample(self.values.to(p.dtype), norm.reshape(self.problems, -1, 1, 2), mode="bilinear",
                               padding_mode="border", align_corners=True)
        return inside.reshape(p.shape[:-1]) + torch.hypot(beyond[..., 0], beyond[..., 1])
