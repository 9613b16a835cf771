"""GRF-MPPI: one planning cycle of Algorithm 1 for B problems x N agents at once.

Every agent solves its own local problem (mean-field factorisation, eq:global_decomposition):
its samples are scored against its own local Gibbs energy H_i (eq:local_gibbs_energy), in which
the other agents appear only through the context (their shared plans, the swarm's occupancy).
The same code serves the batch simulator (many trials), a worker planning one drone (B = N = 1)
and a worker hosting several drones, on CPU or GPU.
"""

from __future__ import annotations

from dataclasses import dataclass, replace

import torch
from torch import Tensor

from groundstation.planner.config import PHASE_GAINS, PlannerConfig
from groundstation.planner.context import PlanningContext
from groundstation.planner.dynamics import Dynamics
from groundstation.planner.energies import UNARY_TERMS, Energy, collision_energy
from groundstation.planner.rollout import Rollout, rollout
from groundstation.planner.sampled_pattern import SampledPattern
from groundstation.planner.sampler import mppi_weights, sample_perturbations, shift_nominal, weighted_controls

SDF_GRID_MARGIN = 1.0  # metres of sampled Phi around the pattern; beyond it Phi grows with the distance to the grid


@dataclass(frozen=True)
class Plan:
    """Result of one cycle.

    control:    [B, N, nu] the first optimal control u*_0, to apply now (zero for agents not alive).
    controls:   [B, N, H, nu] the optimal sequence u*_0..H-1.
    states:     [B, N, H+1, nx] the sequence rolled out from the current state (step 0 = now).
    trajectory: [B, N, H+1, 2] its positions: what an agent shares with its neighbours.
    cost:       [B, N] the lowest sampled trajectory energy min_k S_k.
    """

    control: Tensor
    controls: Tensor
    states: Tensor
    trajectory: Tensor
    cost: Tensor


class GrfMppi:
    """Sampling-based planner (paper Algorithm 1) with a warm-started nominal sequence per agent.

    planner = GrfMppi(cfg)                      # dynamics, device and dtype from cfg unless given
    plan = planner.step(state [B, N, nx], context)
    """

    def __init__(
        self,
        cfg: PlannerConfig,
        dynamics: Dynamics | None = None,
        *,
        device: torch.device | str | None = None,
        dtype: torch.dtype | None = None,
    ) -> None:
        self.cfg = cfg
        self.dynamics = dynamics if dynamics is not None else cfg.dynamics
        self.device = torch.device(device if device is not None else cfg.device)
        self.dtype = dtype if dtype is not None else cfg.torch_dtype
        if len(cfg.noise_std) != self.dynamics.control_dim:
            raise ValueError(f"noise_std has {len(cfg.noise_std)} channels, the dynamics {self.dynamics.control_dim}")
        self.noise_std = torch.tensor(cfg.noise_std, dtype=self.dtype, device=self.device)
        self.generator = torch.Generator(device=self.device).manual_seed(cfg.seed)
        self.terms: dict[str, Energy] = {name: UNARY_TERMS[name] for name in cfg.energies}
        collision = collision_energy(cfg)
        if collision is not None:
            self.terms["collision"] = collision
        self.nominal: Tensor | None = None  # [B, N, H, nu], the warm start
        self._sampled: tuple[object, SampledPattern] | None = None  # (pattern, its sampled Phi), reused while it is unchanged

    def reset(self) -> None:
        """Forget the warm start (a new mission, or the agents changed)."""
        self.nominal = None

    def retune(self, cfg: PlannerConfig) -> None:
        """Plan the next cycles with `cfg`, keeping the warm start: a mission phase's energy gains. Anything else
        differing from the current config (K, H, the terms, the dynamics) raises ValueError."""
        if cfg is self.cfg:
            return
        if replace(cfg, **{name: getattr(self.cfg, name) for name in PHASE_GAINS}) != self.cfg:
            raise ValueError(f"only the energy gains ({', '.join(PHASE_GAINS)}) can change from one cycle to the next")
        self.cfg = cfg

    def step(self, state: Tensor, context: PlanningContext) -> Plan:
        """One cycle: sample K sequences per agent, score them, average, shift the warm start.

        state [B, N, nx] in the dynamics' units -> Plan. A change of B or N resets the warm start.
        """
        b, n = state.shape[:2]
        nominal = self._nominal(b, n)
        noise = sample_perturbations(b, n, self.cfg.samples, self.cfg.horizon, self.noise_std, self.generator)
        return self.optimise(state, context, nominal.unsqueeze(3) + noise)

    def warm_up(self, state: Tensor, context: PlanningContext) -> None:
        """A cycle that leaves no trace on the cycles after it, only what a first cycle builds: torch's first run
        of each kernel and the pattern's sampled SDF (a process's first cycle takes 10-40 ms longer than the
        next on 2 cores). No sample is drawn (the K candidates are the warm start itself) and the warm start
        is put back."""
        kept = self.nominal
        nominal = self._nominal(*state.shape[:2])
        self.optimise(state, context, nominal.unsqueeze(3).expand(-1, -1, -1, self.cfg.samples, -1).clone())
        self.nominal = kept

    def optimise(self, state: Tensor, context: PlanningContext, candidates: Tensor) -> Plan:
        """Score given candidate sequences and update (the deterministic part of a cycle).

        state [B, N, nx], candidates U_k = Ubar + eps_k [B, N, H, K, nu] -> Plan; stores the warm start.
        """
        with torch.inference_mode():
            context = self._with_sampled_pattern(context)
            state = state.to(self.device, self.dtype)
            samples = rollout(self.dynamics, state, candidates.to(self.device, self.dtype), self.cfg.dt)
            costs = self.energy(samples, context).sum(dim=-1)  # S_k, eq:trajectory_energy, [B, N, K]
            weights = mppi_weights(costs, self.cfg.temperature)
            best = self.dynamics.clamp_control(weighted_controls(weights, samples.controls))  # [B, N, H, nu]
            if context.alive is not None:
                best = best * context.alive.to(best)[..., None, None]
            optimal = rollout(self.dynamics, state, best.unsqueeze(3), self.cfg.dt)
            self.nominal = shift_nominal(best)
            return Plan(
                control=best[:, :, 0],
                controls=best,
                states=torch.cat((state.unsqueeze(2), optimal.states[:, :, :, 0]), dim=2),
                trajectory=torch.cat((optimal.start_position.unsqueeze(2), optimal.step_positions[:, :, :, 0]), dim=2),
                cost=costs.min(dim=-1).values,
            )

    def energy(self, samples: Rollout, context: PlanningContext) -> Tensor:
        """Local Gibbs energy H_i of every sample at steps 1..H: the configured terms summed, [B, N, K, H]."""
        total, owned = None, False
        for term in self.terms.values():
            e = term(samples, context, self.cfg)
            if total is None:
                total = e
            elif owned:
                total.add_(e)
            else:  # the first sum is a fresh tensor of ours; later terms are added into it in place
                total, owned = total + e, True
        if total is None:
            return samples.future_positions.new_zeros(samples.future_positions.shape[:-1])
        return total

    def _with_sampled_pattern(self, context: PlanningContext) -> PlanningContext:
        spacing = self.cfg.sdf_grid_spacing
        if spacing == 0 or isinstance(context.pattern, SampledPattern):
            return context
        if self._sampled is None or self._sampled[0] != context.pattern:
            sampled = SampledPattern.sample(context.pattern, spacing, SDF_GRID_MARGIN, device=self.device, dtype=self.dtype)
            self._sampled = (context.pattern, sampled)
        return replace(context, pattern=self._sampled[1])

    def _nominal(self, batch: int, agents: int) -> Tensor:
        shape = (batch, agents, self.cfg.horizon, self.dynamics.control_dim)
        if self.nominal is None or tuple(self.nominal.shape) != shape:
            self.nominal = torch.zeros(shape, dtype=self.dtype, device=self.device)
        return self.nominal
