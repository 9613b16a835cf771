"""Merwe scaled sigma points and the unscented transform, batched in torch (paper "Unscented Transform").

Numerically the same construction as filterpy 2.0's MerweScaledSigmaPoints (Cholesky square root,
point order mean, +columns, -columns) so that a batch of tracks here equals a filterpy filter per track.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import torch
from torch import Tensor


@dataclass(frozen=True)
class MerweWeights:
    """Weights of the 2n+1 sigma points; lambda = alpha^2 (n + kappa) - n."""

    n: int
    alpha: float
    beta: float
    kappa: float

    @property
    def lam(self) -> float:
        return self.alpha**2 * (self.n + self.kappa) - self.n

    def wm_wc(self, *, dtype: torch.dtype, device: torch.device | str | None) -> tuple[Tensor, Tensor]:
        """(Wm [2n+1], Wc [2n+1]) for the mean and the covariance."""
        n, lam = self.n, self.lam
        wm = torch.full((2 * n + 1,), 0.5 / (n + lam), dtype=dtype, device=device)
        wc = wm.clone()
        wm[0] = lam / (n + lam)
        wc[0] = lam / (n + lam) + (1 - self.alpha**2 + self.beta)
        return wm, wc


def sigma_points(mean: Tensor, cov: Tensor, weights: MerweWeights) -> Tensor:
    """chi [..., 2n+1, n] around mean [..., n] with covariance cov [..., n, n]: mean, mean + L_k, mean - L_k.

    L is the lower Cholesky factor of (n + lambda) cov; its columns are the rows of filterpy's upper factor.
    """
    root = torch.linalg.cholesky((weights.n + weights.lam) * cov).mT
    centre = mean.unsqueeze(-2)
    return torch.cat((centre, centre + root, centre - root), dim=-2)


def unscented_transform(chi: Tensor, wm: Tensor, wc: Tensor, noise: Tensor | None = None) -> tuple[Tensor, Tensor]:
    """Mean [..., m] and covariance [..., m, m] of propagated sigma points chi [..., 2n+1, m], plus noise [m, m]."""
    mean = torch.einsum("s,...sm->...m", wm, chi)
    dev = chi - mean.unsqueeze(-2)
    cov = torch.einsum("s,...sa,...sb->...ab", wc, dev, dev)
    if noise is not None:
        cov = cov + noise
    return mean, cov


def ukf_predict(
    mean: Tensor, cov: Tensor, f: Callable[[Tensor], Tensor], weights: MerweWeights, noise: Tensor
) -> tuple[Tensor, Tensor]:
    """One UKF prediction (paper eq:ukf_obstacle / eq:ukf_neighbor): sigma points through f, then the UT.

    mean [..., n], cov [..., n, n], f maps [..., n] -> [..., n], noise Q [n, n]. Returns (mean, cov), same shapes.
    """
    wm, wc = weights.wm_wc(dtype=mean.dtype, device=mean.device)
    return unscented_transform(f(sigma_points(mean, cov, weights)), wm, wc, noise)
