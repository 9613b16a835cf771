"""Obstacle fields of the collision experiments (paper "Collision Avoidance Performance Evaluation").

A swarm starts as a block at x = 0 and flies along +x through a field of static and dynamic
obstacles towards a goal region beyond it; a run lasts until the whole swarm has crossed the field
(about 50 m), before anyone reaches the goal, so that arriving agents never crowd each other. Dynamic obstacles oscillate sinusoidally along a random
direction, p(t) = c + A sin(omega t + phase) d, with peak speed A omega drawn in [0.7, 1.0] m/s.
The planner never sees this law: every step each obstacle's position is measured with Gaussian
noise and fed to a constant-velocity UKF (groundstation.prediction.CvUkf), whose horizon prediction
(mean and covariance) is what the collision potential sees. The baseline sees only the latest
measurement (no prediction, no covariance). Geometry and its calibration: docs/collision.md.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import torch
from torch import Tensor

from groundstation.errors import InputError
from groundstation.patterns import Pattern, build_pattern
from groundstation.planner import Entities
from groundstation.prediction import CvUkf, TrackerConfig, TrackState

SCENARIOS: dict[str, tuple[int, int]] = {"static": (20, 0), "mixed": (10, 10), "dynamic": (0, 20)}  # (static, dynamic)


@dataclass(frozen=True)
class FieldGeometry:
    """Where things are (m, m/s). The field spans x in [field_start, field_end], |y| <= field_half_width."""

    agents: int = 30
    agent_spacing: float = 1.6  # start block: a grid of this pitch centred on the origin
    goal_x: float = 56.0  # the goal region's near edge; it spans x in [goal_x, goal_x + 10], |y| <= 30
    field_start: float = 9.0
    field_end: float = 43.0
    field_half_width: float = 7.0
    obstacle_radius: tuple[float, float] = (0.35, 0.5)
    speed: tuple[float, float] = (0.7, 1.0)  # peak speed A omega of the dynamic obstacles
    amplitude: tuple[float, float] = (2.0, 4.0)  # A
    measurement_std: float = 0.1  # position fixes of the obstacles, per axis
    tracker_acceleration_std: float = 0.6  # white-noise acceleration of the UKF's constant-velocity model

    def start_positions(self, trials: int, *, device: torch.device | str = "cpu") -> Tensor:
        """The start block [trials, agents, 2]: a near-square grid of pitch agent_spacing centred on (0, 0)."""
        cols = math.ceil(math.sqrt(self.agents))
        rows = math.ceil(self.agents / cols)
        k = torch.arange(self.agents)
        grid = torch.stack(((k // cols) - (rows - 1) / 2, (k % cols) - (cols - 1) / 2), dim=-1) * self.agent_spacing
        return grid.to(device=device, dtype=torch.float32).expand(trials, self.agents, 2).clone()

    def goal(self) -> Pattern:
        """The goal region beyond the field: its straight near edge pulls every agent along +x alike."""
        x0, x1, w = self.goal_x, self.goal_x + 10.0, 30.0
        return build_pattern({"polygon": [[x0, -w], [x1, -w], [x1, w], [x0, w]]})


def scenario_counts(name: str, dynamic_obstacles: int | None = None) -> tuple[int, int]:
    """(static, dynamic) obstacle counts of a named scenario; dynamic_obstacles overrides the dynamic count."""
    if name not in SCENARIOS:
        raise InputError(f"expected one of {', '.join(SCENARIOS)}, found {name!r}", where="scenario")
    static, dynamic = SCENARIOS[name]
    return static, dynamic if dynamic_obstacles is None else dynamic_obstacles


@dataclass(frozen=True)
class Obstacles:
    """B trials x O obstacles (float64): p(t) = centre + A (sin(omega t + phase) - sin(phase)) direction.

    centre [B, O, 2] (m, the position at t = 0), radius [B, O] (m), amplitude A [B, O] (m, 0 = static),
    omega [B, O] (rad/s), phase [B, O] (rad), direction [B, O, 2] (unit vectors).
    """

    centre: Tensor
    radius: Tensor
    amplitude: Tensor
    omega: Tensor
    phase: Tensor
    direction: Tensor

    @staticmethod
    def draw(geometry: FieldGeometry, static: int, dynamic: int, trials: int, seed: int) -> Obstacles:
        """Random fields; trial b is drawn from seed + b, so a trial is the same whatever the batch it runs in."""
        fields = [_draw_trial(geometry, static, dynamic, seed + b) for b in range(trials)]
        return Obstacles(*(torch.stack(x) for x in zip(*fields)))


def _draw_trial(geo: FieldGeometry, static: int, dynamic: int, seed: int) -> tuple[Tensor, ...]:
    """One trial's obstacles (float64 on the CPU, so every device draws the same field)."""
    g = torch.Generator().manual_seed(seed)
    o = static + dynamic

    def uniform(lo_hi: tuple[float, float], *shape: int) -> Tensor:
        return lo_hi[0] + (lo_hi[1] - lo_hi[0]) * torch.rand(*shape, generator=g, dtype=torch.float64)

    centre = torch.stack((uniform((geo.field_start, geo.field_end), o), uniform((-geo.field_half_width, geo.field_half_width), o)), dim=-1)
    radius = uniform(geo.obstacle_radius, o)
    moving = torch.arange(o) >= static
    amp = torch.where(moving, uniform(geo.amplitude, o), torch.zeros(o, dtype=torch.float64))
    speed = uniform(geo.speed, o)
    omega = torch.where(moving, speed / amp.clamp_min(1e-9), torch.zeros(o, dtype=torch.float64))
    phase = uniform((0.0, 2 * math.pi), o)
    angle = uniform((0.0, math.pi), o)
    direction = torch.stack((angle.cos(), angle.sin()), dim=-1)
    return centre, radius, amp, omega, phase, direction


class ObstacleField:
    """B trials of obstacles advanced in lockstep with the batch simulator (its `world` hook).

    observe() -> Entities for the planner (O obstacles shared by every agent of a trial);
    advance() moves the obstacles one step; collided(positions, alive, agent_radius) -> [B, N] bool.
    """

    def __init__(
        self,
        obstacles: Obstacles,
        *,
        horizon: int,
        dt: float,
        predict: bool,
        measurement_std: float,
        tracker_acceleration_std: float,
        seed: int = 0,
        device: torch.device | str = "cpu",
        dtype: torch.dtype = torch.float32,
    ) -> None:
        self.horizon, self.dt, self.predict, self.measurement_std = horizon, dt, predict, measurement_std
        self.device, self.dtype = torch.device(device), dtype
        o = Obstacles(*(getattr(obstacles, f).to(self.device) for f in Obstacles.__dataclass_fields__))
        self.count = o.centre.shape[1]
        self.centre, self.radius = o.centre, o.radius
        self.amplitude, self.omega, self.phase, self.direction = o.amplitude, o.omega, o.phase, o.direction
        self.tracker = CvUkf(TrackerConfig(dt=dt, acceleration_std=tracker_acceleration_std, measurement_std=measurement_std))
        self.noise = torch.Generator(device=self.device).manual_seed(seed + 7919)
        self.step_index = 0
        self.tracks: TrackState | None = None

    @staticmethod
    def scenario(
        geometry: FieldGeometry, static: int, dynamic: int, trials: int, *, horizon: int, dt: float, predict: bool,
        seed: int = 0, device: torch.device | str = "cpu", dtype: torch.dtype = torch.float32,
    ) -> ObstacleField:
        """A random field of the collision experiments (geometry's obstacles, noise and tracker)."""
        return ObstacleField(
            Obstacles.draw(geometry, static, dynamic, trials, seed), horizon=horizon, dt=dt, predict=predict,
            measurement_std=geometry.measurement_std, tracker_acceleration_std=geometry.tracker_acceleration_std,
            seed=seed, device=device, dtype=dtype,
        )

    def true_positions(self, step: int | None = None) -> Tensor:
        """Obstacle centres [B, O, 2] (m) at `step` (default: now), float64."""
        t = (self.step_index if step is None else step) * self.dt
        offset = self.amplitude * torch.sin(self.omega * t + self.phase) - self.amplitude * torch.sin(self.phase)
        return self.centre + offset.unsqueeze(-1) * self.direction

    def observe(self) -> Entities:
        """Measure every obstacle now, update its UKF track and return what the planner sees.

        predict=True: the UKF's horizon prediction, mean [B, 1, O, H+1, 2] with covariance.
        predict=False (baseline): the latest measurement held over the horizon, no covariance.
        """
        truth = self.true_positions()
        fix = truth + torch.randn(truth.shape, generator=self.noise, dtype=truth.dtype, device=truth.device) * self.measurement_std
        self.tracks = self.tracker.start(fix) if self.tracks is None else self.tracker.step(self.tracks, fix)
        radius = self.radius.to(self.dtype)
        if not self.predict:
            held = fix.unsqueeze(-2).expand(*fix.shape[:-1], self.horizon + 1, 2)
            return Entities.shared(held.to(self.dtype), radius)
        mean, cov = self.tracker.predict_horizon(self.tracks, self.horizon)
        return Entities.shared(mean.to(self.dtype), radius, cov=cov.to(self.dtype))

    def advance(self) -> None:
        """The obstacles move one step of dt."""
        self.step_index += 1

    def clearance(self, positions: Tensor) -> Tensor:
        """Centre distance minus obstacle radius [B, N, O] (m) from agents positions [B, N, 2] to the true obstacles."""
        truth = self.true_positions().to(positions.dtype)
        return torch.cdist(positions, truth) - self.radius.to(positions.dtype).unsqueeze(1)

    def collided(self, positions: Tensor, alive: Tensor, agent_radius: float) -> Tensor:
        """[B, N] living agents whose centre is closer than agent_radius + r_obstacle to an obstacle centre."""
        if self.count == 0:
            return torch.zeros_like(alive)
        return (self.clearance(positions) < agent_radius).any(dim=-1) & alive
