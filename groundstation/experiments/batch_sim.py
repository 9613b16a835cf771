"""Batch simulator: many trials of a swarm planned by GRF-MPPI in one batch (the paper's tables).

Every step: each trial's pattern is elastically sized to its living agents (s = sqrt(N / N_ref)),
each agent plans against its neighbours' plans of the previous cycle, the true double integrator
moves with process noise on the controls (eq:dynamics), colliding agents are removed and counted
(EVALUATION.md: centres closer than 2 r_agent), scheduled removals happen, and the formation
metrics (groundstation.metrics) are taken over the living agents against the current pattern.

It lives in groundstation.experiments, not in sim_backend, because it imports the planner.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import Protocol

import torch
from torch import Tensor

from groundstation.metrics import cover_radius, coverage, min_separation, pattern_score, uniformity
from groundstation.patterns import Pattern, elastic_scale, inside_lattice, pattern_area
from groundstation.patterns.moving import horizon_shift
from groundstation.planner import (
    Entities,
    GrfMppi,
    PlannerConfig,
    PlanningContext,
    advance_plans,
    hold_plans,
    neighbour_entities,
    pattern_batch,
)

METRIC_SPACING = 0.05  # metres, the coverage lattice of EVALUATION.md


@dataclass(frozen=True)
class Removal:
    """Agents removed at random before planning step `step`: counts[b] of them in trial b."""

    step: int
    counts: tuple[int, ...]


@dataclass(frozen=True)
class SimResult:
    """One batch run. T steps, B trials, N agents; metrics are taken after each step's move.

    positions:      [T+1, B, N, 2] metres (index 0: initial), dead agents frozen where they vanished.
    alive:          [T+1, B, N] bool.
    coverage, uniformity, pattern_score: [T, B] against each trial's current (elastically sized) pattern.
    min_separation: [T, B] metres, the closest pair of living agents after each step (before collision removal).
    collisions:     [B] agents removed because they collided (with each other or with the world's obstacles).
    scale:          [T, B] elastic scale s = sqrt(N_alive / N_ref) of each trial's pattern.
    """

    positions: Tensor
    alive: Tensor
    coverage: Tensor
    uniformity: Tensor
    pattern_score: Tensor
    min_separation: Tensor
    collisions: Tensor
    scale: Tensor
    controls: Tensor  # [T, B, N, nu] the planned control applied at each step (zero for dead agents)
    states: Tensor  # [T+1, B, N, nx] the true states (the dynamics' own units), dead agents frozen


class _SizedPatterns:
    """Each living-agent count's elastically scaled pattern with its coverage lattice and r_cover, built once."""

    def __init__(self, base: Pattern, reference_agents: int, device: torch.device) -> None:
        self.base, self.reference, self.device = base, reference_agents, device
        self._cache: dict[int, tuple[Pattern, Tensor, float]] = {}

    def get(self, agents: int) -> tuple[Pattern, Tensor, float]:
        if agents not in self._cache:
            # a trial with nobody left plans nobody: any pattern serves, and elastic scaling to 0 is undefined
            pattern = self.base if agents in (0, self.reference) else elastic_scale(self.base, agents, self.reference)
            lattice = inside_lattice(pattern, METRIC_SPACING, device=self.device)
            self._cache[agents] = (pattern, lattice, cover_radius(pattern_area(pattern, METRIC_SPACING), max(agents, 1)))
        return self._cache[agents]


class PatternSchedule(Protocol):
    """A pattern that changes and travels during a run (a mission's phases, groundstation.experiments.mission_sim).

    pattern(t): the pattern flown during step t, in its own frame, sized for the full swarm (it is
    elastically scaled like a static one); centres: [T+1, 2] m, where that frame's origin is at each
    step (Phi_t(p) = Phi(p - c_t), paper Dynamic Pattern Adaptation). The planner scores rollout step k
    against the pattern at c_{t+k}; metrics after step t are taken against pattern(t) at c_{t+1}.
    """

    centres: Tensor

    def pattern(self, step: int) -> Pattern: ...


class World(Protocol):
    """What the sim advances besides the agents, e.g. an obstacle field (experiments.collision_scenarios)."""

    def observe(self) -> Entities | None:
        """What the planner sees of the world now (tracked obstacles), taken before planning."""

    def advance(self) -> None:
        """Move the world one step of dt."""

    def collided(self, positions: Tensor, alive: Tensor, agent_radius: float) -> Tensor:
        """[B, N] living agents at positions [B, N, 2] that hit something of the world."""


# shared plans of the previous cycle [B, N, H+1, 2] -> (plans aligned to start now, their covariance or None)
NeighbourPrediction = Callable[[Tensor], "tuple[Tensor, Tensor | None]"]


def random_positions(
    trials: int, agents: int, half_width: float, min_distance: float, seed: int, *, device: torch.device | str = "cpu"
) -> Tensor:
    """Uniform positions in [-half_width, half_width]^2 with no two closer than min_distance.

    Trial b draws from seed + b (so trial b is the same whatever the batch). -> [B, N, 2] metres.
    """
    out = torch.empty(trials, agents, 2, dtype=torch.float64)
    for b in range(trials):
        gen = torch.Generator().manual_seed(seed + b)
        placed: list[Tensor] = []
        while len(placed) < agents:
            candidate = (torch.rand(2, generator=gen, dtype=torch.float64) * 2 - 1) * half_width
            if all(float((candidate - q).norm()) >= min_distance for q in placed):
                placed.append(candidate)
        out[b] = torch.stack(placed)
    return out.to(device=device, dtype=torch.float32)


def _remove_random(alive: Tensor, counts: Sequence[int], gen: torch.Generator) -> Tensor:
    """alive [B, N] with counts[b] living agents of trial b chosen uniformly and removed."""
    alive = alive.clone()
    for b, count in enumerate(counts):
        living = alive[b].nonzero().flatten()
        if count > living.numel():
            raise ValueError(f"trial {b}: cannot remove {count} of {living.numel()} living agents")
        chosen = living[torch.randperm(living.numel(), generator=gen, device="cpu")[:count].to(living.device)]
        alive[b, chosen] = False
    return alive


def _collided(positions: Tensor, alive: Tensor, contact: float) -> Tensor:
    """[B, N] living agents whose centre is closer than `contact` to another living agent's."""
    d = torch.cdist(positions, positions)
    n = positions.shape[1]
    blocked = torch.eye(n, dtype=torch.bool, device=positions.device) | ~alive.unsqueeze(1) | ~alive.unsqueeze(2)
    return (d.masked_fill(blocked, math.inf) < contact).any(dim=-1) & alive


def simulate(
    cfg: PlannerConfig,
    pattern: Pattern | PatternSchedule,
    initial_positions: Tensor,
    steps: int,
    *,
    initial_velocities: Tensor | None = None,
    removal: Removal | None = None,
    process_noise_std: float = 0.1,
    seed: int = 0,
    on_step: Callable[[int], None] | None = None,
    world: World | None = None,
    neighbour_prediction: NeighbourPrediction | None = None,
    settings: Callable[[int], PlannerConfig] | None = None,
) -> SimResult:
    """Run B trials of N agents for `steps` steps of cfg.dt seconds from rest at initial_positions [B, N, 2]
    (or moving with initial_velocities [B, N, 2] m/s). A PatternSchedule instead of a Pattern moves and changes it.

    The planner's sampler is seeded with cfg.seed, the process noise and the removals with `seed`.
    process_noise_std: std of the true controls' perturbation on each channel (control units).
    on_step(t) is called after every step (progress bars).
    world: obstacles seen by the planner and hit by the agents; neighbour_prediction replaces
    advance_plans (e.g. the UKF roll-forward with covariance, groundstation.prediction).
    settings(t): the planner's config during step t, cfg with other energy gains (a mission phase's; GrfMppi.retune).
    """
    device, dtype = torch.device(cfg.device), cfg.torch_dtype
    planner = GrfMppi(cfg)
    dyn = planner.dynamics
    b, n = initial_positions.shape[:2]
    pos0 = initial_positions.to(device, dtype)
    state = dyn.state_from(pos0, torch.zeros_like(pos0) if initial_velocities is None else initial_velocities.to(pos0))
    alive = torch.ones(b, n, dtype=torch.bool, device=device)
    gen = torch.Generator(device=device).manual_seed(seed)
    removal_gen = torch.Generator().manual_seed(seed + 1)
    schedule = None if isinstance(pattern, Pattern) else pattern
    sizes: dict[Pattern, _SizedPatterns] = {}
    centres = None if schedule is None else schedule.centres.to(device, dtype)
    if centres is not None and centres.shape[0] < steps + 1:
        raise ValueError(f"the schedule has {centres.shape[0]} centres, a run of {steps} steps needs {steps + 1}")
    shared: Tensor | None = None
    collisions = torch.zeros(b, dtype=torch.long, device=device)
    positions, alives, states = [pos0], [alive], [state]
    records: dict[str, list[Tensor]] = {k: [] for k in ("coverage", "uniformity", "pattern_score", "min_separation", "scale", "controls")}

    with torch.inference_mode():
        for t in range(steps):
            if removal is not None and t == removal.step:
                alive = _remove_random(alive, removal.counts, removal_gen)
            counts = alive.sum(dim=1).tolist()
            base = pattern if schedule is None else schedule.pattern(t)
            sized = sizes.setdefault(base, _SizedPatterns(base, n, device))
            placed = [sized.get(c)[0] for c in sorted(set(counts))]
            shift = None
            if centres is not None:
                placed = [p.translated(centres[t].tolist()) for p in placed]
                shift = horizon_shift(centres, t, cfg.horizon).unsqueeze(0)
            by_count = dict(zip(sorted(set(counts)), placed))
            region = pattern_batch([by_count[c] for c in counts]) if len(by_count) > 1 else placed[0]
            pos = dyn.position(state)
            plan_cov = None
            if shared is None:
                plans = hold_plans(pos, cfg.horizon)
            elif neighbour_prediction is None:
                plans = advance_plans(shared)
            else:
                plans, plan_cov = neighbour_prediction(shared)
            neighbours = neighbour_entities(
                pos, plans, alive, cfg.sensing_radius, cfg.max_neighbours, cfg.agent_radius, shared_cov=plan_cov
            )
            obstacles = None if world is None else world.observe()
            context = PlanningContext(
                pattern=region, occupants=pos, occupant_valid=alive, neighbours=neighbours, obstacles=obstacles, alive=alive,
                pattern_shift=shift,
            )
            if settings is not None:
                planner.retune(settings(t))
            plan = planner.step(state, context)
            records["controls"].append(plan.control)
            shared = plan.trajectory
            noise = torch.randn(plan.control.shape, generator=gen, device=device, dtype=dtype) * process_noise_std
            moved = dyn.step(state, plan.control + noise, cfg.dt)
            state = torch.where(alive.unsqueeze(-1), moved, state)
            pos = dyn.position(state)
            if world is not None:
                world.advance()

            records["min_separation"].append(min_separation(pos, alive))
            hit = _collided(pos, alive, 2 * cfg.agent_radius)
            if world is not None:
                hit = hit | world.collided(pos, alive, cfg.agent_radius)
            collisions += hit.sum(dim=1)
            alive = alive & ~hit
            _record_metrics(records, pos if centres is None else pos - centres[t + 1], alive, sized, n)
            positions.append(pos)
            alives.append(alive)
            states.append(state)
            if on_step is not None:
                on_step(t)

    stacked = {k: torch.stack(v) for k, v in records.items()}
    return SimResult(
        positions=torch.stack(positions).cpu(),
        alive=torch.stack(alives).cpu(),
        coverage=stacked["coverage"].cpu(),
        uniformity=stacked["uniformity"].cpu(),
        pattern_score=stacked["pattern_score"].cpu(),
        min_separation=stacked["min_separation"].cpu(),
        collisions=collisions.cpu(),
        scale=stacked["scale"].cpu(),
        controls=stacked["controls"].cpu(),
        states=torch.stack(states).cpu(),
    )


def _record_metrics(records: dict[str, list[Tensor]], pos: Tensor, alive: Tensor, sized: _SizedPatterns, n_ref: int) -> None:
    """Append coverage, uniformity, pattern score and scale [B] of this step, trials grouped by living count."""
    b = pos.shape[0]
    cover, unif, score, scale = (torch.full((b,), math.nan, dtype=pos.dtype, device=pos.device) for _ in range(4))
    counts = alive.sum(dim=1)
    for count in counts.unique().tolist():
        members = (counts == count).nonzero().flatten()
        scale[members] = math.sqrt(count / n_ref)
        if count == 0:
            continue
        pattern, lattice, r_cover = sized.get(count)
        p, a = pos[members], alive[members]
        cover[members] = coverage(p, lattice, r_cover, a)
        unif[members] = uniformity(p, a)
        score[members] = pattern_score(p, pattern, a)
    records["coverage"].append(cover)
    records["uniformity"].append(unif)
    records["pattern_score"].append(score)
    records["scale"].append(scale)
