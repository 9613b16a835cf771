"""The MPPI sampling distribution and update (paper eq:control_param, eq:monte_carlo, Algorithm 1).

U_k = Ubar + eps_k, eps_k ~ N(0, Sigma_U) with Sigma_U diagonal; the update is
u*_t = sum_k w_k u_{k,t} with w = softmax(-(S - min S) / lambda). The nominal
Ubar of the next cycle is u* shifted by one step (warm start).
"""

from __future__ import annotations

import torch
from torch import Tensor


def sample_perturbations(
    batch: int, agents: int, samples: int, horizon: int, noise_std: Tensor, generator: torch.Generator
) -> Tensor:
    """eps ~ N(0, diag(noise_std^2)): noise_std [nu] -> [B, N, H, K, nu] (time-major), drawn from `generator`."""
    shape = (batch, agents, horizon, samples, noise_std.shape[0])
    eps = torch.randn(shape, generator=generator, dtype=noise_std.dtype, device=noise_std.device)
    return eps * noise_std


def mppi_weights(costs: Tensor, temperature: float) -> Tensor:
    """Normalised importance weights (eq:monte_carlo): costs S [..., K] -> w [..., K], summing to 1.

    Subtracting min S changes nothing mathematically and keeps exp() from underflowing.
    """
    shifted = costs - costs.min(dim=-1, keepdim=True).values
    return torch.softmax(-shifted / temperature, dim=-1)


def weighted_controls(weights: Tensor, controls: Tensor) -> Tensor:
    """u*_t = sum_k w_k u_{k,t}: weights [..., K], controls [..., H, K, nu] -> [..., H, nu]."""
    return (weights.unsqueeze(-2).unsqueeze(-2) @ controls).squeeze(-2)


def shift_nominal(controls: Tensor) -> Tensor:
    """Warm start: [..., H, nu] -> [..., H, nu] with step t taking step t+1, the last step repeated."""
    return torch.cat((controls[..., 1:, :], controls[..., -1:, :]), dim=-2)
