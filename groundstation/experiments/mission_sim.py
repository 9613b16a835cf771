"""A mission file flown in the batch simulator: its phases as a moving-pattern schedule, its obstacles as a world.

The benches of Experiments 5 and 6 (`gs bench sysu`, `gs bench fixedwing`) read their mission files
through this module, so the numbers come from the same file that `gs validate` checks and `gs launch`
flies. What the batch simulator takes from a mission:

- the enabled drones (one group) at their initial positions; a fixed-wing swarm starts airborne,
  at the first phase's speed along its path (it cannot hover), a quadrotor swarm at rest;
- every phase's pattern, built for the swarm's size (`area_per_agent`), placed at its `centre` or
  moving along its `path` at `speed` (Phi_t(p) = Phi(p - c(t)), groundstation.patterns.moving);
- phase ends: `waypoint` (the centre reached the end of its path, a WaypointArrival latch),
  `timeout`, and the `timeout_s` cap. The schedule is fixed before the run because none of these
  depends on the swarm; `converged` and `operator` triggers do, so this bench refuses them;
- the obstacles, moving by the schema's law centre + amplitude sin(omega t + phase) direction, seen by
  the planner only through noisy position fixes and a constant-velocity UKF (as in Experiment 3);
- the planner section (PlannerConfig), with the bench's overrides (samples, seed, device).
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import asdict, dataclass
from pathlib import Path
from typing import Any

import torch
from torch import Tensor

from groundstation.errors import InputError
from groundstation.experiments.batch_sim import SimResult, simulate
from groundstation.mission import Mission, Obstacles, Phase, TimeoutTrigger, WaypointTrigger, load_mission
from groundstation.mission.schema import BUILTIN_ROBOT_TYPES
from groundstation.patterns import Pattern, build_pattern, canonical_name
from groundstation.patterns.moving import PathMotion, WaypointArrival
from groundstation.planner import Entities, PlannerConfig
from groundstation.prediction import CvUkf, NeighbourPredictionConfig, TrackerConfig, TrackState, roll_forward_shared_trajectory

MAX_STEPS = 100_000  # a schedule longer than this is a mistake in the file (a very slow path), not a mission


@dataclass(frozen=True)
class PhaseSpan:
    """One phase of the schedule: steps first..last (inclusive), the pattern flown and its short name."""

    name: str
    pattern_name: str
    pattern: Pattern
    first: int
    last: int

    @property
    def steps(self) -> int:
        return self.last - self.first + 1


@dataclass(frozen=True)
class MissionSchedule:
    """The mission's phases step by step (satisfies batch_sim.PatternSchedule).

    spans: the phases in order; centres: [T+1, 2] m, the pattern frame's origin at every step
    (index T: after the last step); T = spans[-1].last + 1 is the number of steps to simulate.
    """

    spans: tuple[PhaseSpan, ...]
    centres: Tensor

    @property
    def steps(self) -> int:
        return self.spans[-1].last + 1

    def pattern(self, step: int) -> Pattern:
        return self.span_of(step).pattern

    def span_of(self, step: int) -> PhaseSpan:
        return self.spans[self.phase_index(step)]

    def phase_index(self, step: int) -> int:
        """The index in mission.phases of the phase flown during `step` (the last one after the end)."""
        return next((i for i, s in enumerate(self.spans) if s.first <= step <= s.last), len(self.spans) - 1)

    @staticmethod
    def from_mission(mission: Mission, dt: float) -> MissionSchedule:
        """Step every phase's centre until its trigger fires; the next phase's clock starts at that step."""
        group = _single_group(mission)
        agents = len(mission.drones)
        spans: list[PhaseSpan] = []
        centres: list[tuple[float, float]] = []
        start = 0  # the step at which this phase's clock reads 0
        for i, phase in enumerate(mission.phases):
            where = f"phases[{i}]"
            part = phase.for_group(group)
            pattern = build_pattern(part.pattern, agents=agents, area_per_agent=mission.area_per_agent, where=f"{where}.pattern")
            motion = PathMotion(part.path, part.speed) if part.path is not None else None
            fixed = part.centre if part.centre is not None else (0.0, 0.0)
            ends = _phase_end(phase, motion, where)
            first = 0 if i == 0 else start + 1
            step = first
            while True:
                clock = (step - start) * dt
                centre = motion.centre(clock) if motion is not None else fixed
                centres.append(centre)
                if ends(clock, centre) or step - first >= MAX_STEPS:
                    break
                step += 1
            if step - first >= MAX_STEPS:
                raise InputError(f"the phase would last more than {MAX_STEPS} steps", where=where)
            spans.append(PhaseSpan(phase.name, _pattern_name(part.pattern), pattern, first, step))
            start = step
        centres.append(centres[-1])  # after the last step the pattern stays where it ended
        return MissionSchedule(tuple(spans), torch.tensor(centres, dtype=torch.float64))


def _single_group(mission: Mission) -> str:
    groups = mission.group_names
    if len(groups) != 1:
        raise InputError(f"the batch bench flies one group, the mission has {len(groups)} ({', '.join(groups)})", where="robots")
    return groups[0]


def _phase_end(phase: Phase, motion: PathMotion | None, where: str) -> Callable[[float, tuple[float, float]], bool]:
    """The phase's end test on (phase clock s, centre m): its trigger or its timeout_s cap, whichever comes first."""
    cap = math.inf if phase.timeout_s is None else phase.timeout_s
    trigger = phase.trigger
    if isinstance(trigger, WaypointTrigger):
        assert motion is not None, "mission checks: a waypoint trigger needs a path"
        latch = WaypointArrival(motion.path[-1])
        return lambda clock, centre: latch.update(centre) or clock >= cap
    if isinstance(trigger, TimeoutTrigger):
        return lambda clock, centre: clock >= min(trigger.after_s, cap)
    raise InputError(f"the batch bench runs waypoint and timeout triggers, found {trigger.type!r} (it depends on the "
                     "swarm: fly it with gs launch)", where=f"{where}.trigger.type")


def _pattern_name(desc: Any) -> str:
    """The library name of a description ('S'), or 'custom' for a polygon or composition."""
    name = desc if isinstance(desc, str) else desc.get("name") if isinstance(desc, dict) else None
    return (canonical_name(name) or name) if isinstance(name, str) else "custom"


class MissionObstacles:
    """The mission's obstacles for B trials (batch_sim.World): the same field, different measurement noise.

    Static obstacles have amplitude 0. Positions at step k (mission time k dt) follow the schema:
    centre + amplitude sin(omega t + phase) direction. The planner sees UKF tracks of noisy fixes.
    """

    def __init__(
        self,
        obstacles: Obstacles,
        trials: int,
        *,
        horizon: int,
        dt: float,
        measurement_std: float = 0.1,
        acceleration_std: float = 0.6,
        seed: int = 0,
        device: torch.device | str = "cpu",
        dtype: torch.dtype = torch.float32,
    ) -> None:
        items = [(o.centre, o.radius, 0.0, 0.0, 0.0, (1.0, 0.0)) for o in obstacles.static]
        items += [(o.centre, o.radius, o.amplitude, o.angular_frequency, o.phase, o.direction) for o in obstacles.dynamic]
        if not items:
            raise ValueError("a mission without obstacles needs no obstacle world")
        f64 = dict(dtype=torch.float64, device=device)
        self.centre = torch.tensor([c for c, *_ in items], **f64)  # [O, 2]
        self.radius = torch.tensor([r for _, r, *_ in items], **f64)  # [O]
        self.amplitude, self.omega, self.phase = (torch.tensor([it[k] for it in items], **f64) for k in (2, 3, 4))
        direction = torch.tensor([d for *_, d in items], **f64)
        self.direction = direction / direction.norm(dim=-1, keepdim=True)
        self.trials, self.horizon, self.dt, self.measurement_std = trials, horizon, dt, measurement_std
        self.dtype = dtype
        self.tracker = CvUkf(TrackerConfig(dt=dt, acceleration_std=acceleration_std, measurement_std=measurement_std))
        self.noise = torch.Generator(device=device).manual_seed(seed + 7919)
        self.step_index = 0
        self.tracks: TrackState | None = None

    @property
    def count(self) -> int:
        return self.centre.shape[0]

    def true_positions(self, step: int | None = None) -> Tensor:
        """Obstacle centres [B, O, 2] (m, float64) at `step` (default: now)."""
        t = (self.step_index if step is None else step) * self.dt
        p = self.centre + (self.amplitude * torch.sin(self.omega * t + self.phase)).unsqueeze(-1) * self.direction
        return p.expand(self.trials, -1, -1)

    def observe(self) -> Entities:
        """Fix every obstacle now (Gaussian noise), update its track, return the UKF's horizon prediction."""
        truth = self.true_positions()
        fix = truth + torch.randn(truth.shape, generator=self.noise, dtype=truth.dtype, device=truth.device) * self.measurement_std
        self.tracks = self.tracker.start(fix) if self.tracks is None else self.tracker.step(self.tracks, fix)
        mean, cov = self.tracker.predict_horizon(self.tracks, self.horizon)
        radius = self.radius.to(self.dtype).expand(self.trials, -1)
        return Entities.shared(mean.to(self.dtype), radius, cov=cov.to(self.dtype))

    def advance(self) -> None:
        self.step_index += 1

    def clearance(self, positions: Tensor, step: int | None = None) -> Tensor:
        """Centre distance minus obstacle radius [B, N, O] (m) from agents at positions [B, N, 2] to the true obstacles."""
        truth = self.true_positions(step).to(positions.dtype)
        return torch.cdist(positions, truth) - self.radius.to(positions.dtype)

    def collided(self, positions: Tensor, alive: Tensor, agent_radius: float) -> Tensor:
        """[B, N] living agents whose centre is closer than agent_radius + r_obstacle to an obstacle centre."""
        return (self.clearance(positions) < agent_radius).any(dim=-1) & alive


def vehicle(mission: Mission) -> str:
    """The vehicle every enabled drone of the mission is (mission checks guarantee one kind)."""
    types = {**BUILTIN_ROBOT_TYPES, **mission.robot_types}
    return types[mission.drones[0].type].vehicle


@dataclass(frozen=True)
class MissionRun:
    """A mission flown B times: the raw run, its schedule and world, the planner it ran."""

    result: SimResult
    schedule: MissionSchedule
    world: MissionObstacles | None
    cfg: PlannerConfig
    agent_radius: float
    neighbour_prediction: NeighbourPredictionConfig


def phase_gains(mission: Mission) -> dict[str, dict[str, Any]]:
    """Phase name -> the energy gains its `planner` changes, for the phases that change any (results files)."""
    return {p.name: p.planner for p in mission.phases if p.planner}


def planner_config(mission: Mission, *, samples: int | None, seed: int, device: str) -> PlannerConfig:
    """The mission's planner section with the bench's overrides (K only when given)."""
    data = {**mission.planner, "seed": seed, "device": device, **({} if samples is None else {"samples": samples})}
    return PlannerConfig.from_mapping(data, where="planner")


def fly_mission(
    mission: Mission,
    *,
    trials: int,
    samples: int | None = None,
    seed: int = 0,
    device: str = "cpu",
    process_noise_std: float = 0.1,
    measurement_std: float = 0.1,
    tracker_acceleration_std: float = 0.6,
    neighbour_prediction: NeighbourPredictionConfig | None = None,
    on_step: Callable[[int], None] | None = None,
) -> MissionRun:
    """Fly the mission `trials` times in one batch: trial b differs by its process and measurement noise.

    measurement_std (m) and tracker_acceleration_std (m/s^2, the UKF's white-noise acceleration) set
    what the planner sees of the obstacles; neighbour_prediction rolls the neighbours' shared plans
    forward one UKF step with a covariance (eq:ukf_neighbor; default: the mission's prediction.neighbours, as the
    runtime's workers use it).
    The agents' collision radius is their robot type's; the planner's agent_radius must match it
    (the mission file keeps them equal), else InputError.
    """
    cfg = planner_config(mission, samples=samples, seed=seed, device=device)
    types = {**BUILTIN_ROBOT_TYPES, **mission.robot_types}
    radius = types[mission.drones[0].type].radius
    if not math.isclose(cfg.agent_radius, radius):
        raise InputError(f"expected the robot type's radius {radius:g} m, found {cfg.agent_radius:g}", where="planner.agent_radius")
    schedule = MissionSchedule.from_mission(mission, cfg.dt)
    start = torch.tensor([r.initial_position[:2] for r in mission.drones], dtype=torch.float32)
    start = start.expand(trials, -1, -1).to(cfg.device)
    velocity = None
    if vehicle(mission) == "fixed_wing":
        lead = (schedule.centres[1] - schedule.centres[0]) / cfg.dt
        velocity = lead.to(start).expand_as(start)
    world = None
    if mission.obstacles.static or mission.obstacles.dynamic:
        world = MissionObstacles(mission.obstacles, trials, horizon=cfg.horizon, dt=cfg.dt, measurement_std=measurement_std,
                                 acceleration_std=tracker_acceleration_std, seed=seed, device=cfg.device, dtype=cfg.torch_dtype)
    prediction = neighbour_prediction or NeighbourPredictionConfig.from_mapping(mission.prediction.neighbours)

    def neighbours(shared: Tensor) -> tuple[Tensor, Tensor]:
        return roll_forward_shared_trajectory(shared, None, horizon_dt=cfg.dt, age=1, config=prediction)

    phase_cfgs = cfg.for_phases([p.planner for p in mission.phases])
    result = simulate(cfg, schedule, start, schedule.steps, initial_velocities=velocity, process_noise_std=process_noise_std,
                      seed=seed, on_step=on_step, world=world, neighbour_prediction=neighbours,
                      settings=lambda t: phase_cfgs[schedule.phase_index(t)])
    return MissionRun(result=result, schedule=schedule, world=world, cfg=cfg, agent_radius=radius,
                      neighbour_prediction=prediction)


@dataclass(frozen=True)
class MissionProtocol:
    """What one batch run of a mission file fixes beyond the file: the bench's flags and the noise model
    (the mission fixes agents, obstacles, phases and planner gains). Each bench subclasses it with its defaults."""

    mission: Path
    trials: int = 3
    samples: int | None = None  # K; None: the mission's planner.samples
    seed: int = 0
    device: str = "cpu"
    process_noise_std: float = 0.1  # on each control channel of the true dynamics
    measurement_std: float = 0.1  # m, per axis, of every obstacle fix
    tracker_acceleration_std: float = 0.6  # m/s^2: the obstacle UKF's white-noise acceleration
    neighbour_prediction: NeighbourPredictionConfig | None = None  # None: the mission's prediction.neighbours

    def fly(self, *, on_step: Callable[[int], None] | None = None) -> tuple[Mission, MissionRun]:
        """Load the mission and fly it `trials` times in one batch."""
        mission = load_mission(self.mission)
        run = fly_mission(mission, trials=self.trials, samples=self.samples, seed=self.seed, device=self.device,
                          process_noise_std=self.process_noise_std, measurement_std=self.measurement_std,
                          tracker_acceleration_std=self.tracker_acceleration_std,
                          neighbour_prediction=self.neighbour_prediction, on_step=on_step)
        return mission, run

    def describe(self, mission: Mission, run: MissionRun, steps: int) -> dict[str, Any]:
        """The results file's `protocol` fields every mission bench shares."""
        return {"mission": str(self.mission), "agents": len(mission.drones), "trials": self.trials, "steps": steps,
                "samples": run.cfg.samples, "horizon": run.cfg.horizon, "seed": self.seed, "dt": run.cfg.dt,
                "process_noise_std": self.process_noise_std, "measurement_std_m": self.measurement_std,
                "tracker_acceleration_std": self.tracker_acceleration_std,
                "neighbour_prediction": asdict(run.neighbour_prediction),
                "device": self.device, "threads": torch.get_num_threads()}
