"""The world: steps every virtual Crazyflie at a fixed physics rate, moves obstacles, detects crashes.

Time is sim time, `step_count / physics_hz` (no accumulated rounding). Each step:
deliver the mocked radio's packets that have arrived, step every drone from t to
t + dt, then test for crashes at t + dt (EVALUATION.md, "survival"):
drone-drone closer than r_i + r_j, i.e. 2 r_agent (3-D centre distance; not
between two drones that are both on the floor), drone-obstacle closer than
r_agent + r_obstacle (horizontal distance: obstacles are vertical cylinders).
Every drone has r_agent = config.agent_radius unless added with its own radius.
A crashed drone's motors stop (it falls to the floor) and it ignores commands;
each crash is reported once as a CrashEvent.

The default 240 Hz is a multiple of the 120 Hz motion capture, so every mocap
frame is taken exactly at a physics step.
"""

from __future__ import annotations

import functools
import math
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from drivers.mock_radio import MockRadioConfig, RadioMedium
from groundstation.errors import InputError
from sim_backend.crazyflie import VirtualCrazyflie
from sim_backend.obstacles import Obstacle

Vec3 = tuple[float, float, float]
Quat = tuple[float, float, float, float]


@functools.lru_cache(maxsize=8)
def _pairs(n: int) -> np.ndarray:
    """[n, n] bool, True above the diagonal: each pair of n drones once (np.triu builds it anew each call)."""
    mask = np.triu(np.ones((n, n), dtype=bool), k=1)
    mask.flags.writeable = False
    return mask


@dataclass(frozen=True)
class WorldConfig:
    """physics_hz: steps per sim second; agent_radius: r_agent m; obstacle_marker_z: height (m) at which
    motion capture sees an obstacle's marker."""

    physics_hz: float = 240.0
    agent_radius: float = 0.2
    obstacle_marker_z: float = 1.0

    def __post_init__(self) -> None:
        for name in ("physics_hz", "agent_radius"):
            value = getattr(self, name)
            if not (isinstance(value, (int, float)) and math.isfinite(value) and value > 0):
                raise InputError(f"expected a positive number, found {value!r}", where=f"world.{name}")


@dataclass(frozen=True)
class CrashEvent:
    """kind: "drone-drone" or "drone-obstacle"; distance: centre distance (m) when detected; time: sim s."""

    time: float
    kind: str
    drone: str
    other: str
    distance: float


@dataclass(frozen=True)
class BodyPose:
    """A rigid body's true pose: position m, quaternion (x, y, z, w)."""

    name: str
    position: Vec3
    quaternion: Quat


class World:
    """Virtual Crazyflies, obstacles and (optionally) the mocked radio's air, on one sim clock."""

    def __init__(self, config: WorldConfig | None = None, *, radio: MockRadioConfig | None = None) -> None:
        """With `radio`, the world owns a mocked Crazyradio air (`self.radio`) on its clock; open links on it
        with `drivers.mock_radio.MockRadioDriver(world.radio)`."""
        self.config = config or WorldConfig()
        self.dt = 1.0 / self.config.physics_hz
        self.radio: RadioMedium | None = RadioMedium(lambda: self.time, radio) if radio is not None else None
        self.step_count = 0
        self.crazyflies: dict[str, VirtualCrazyflie] = {}
        self.radii: dict[str, float] = {}
        self.obstacles: dict[str, Obstacle] = {}
        self.crash_events: list[CrashEvent] = []

    @property
    def time(self) -> float:
        return self.step_count / self.config.physics_hz

    def add_crazyflie(self, cf: VirtualCrazyflie, *, radius: float | None = None) -> VirtualCrazyflie:
        """Add a drone; `radius` (m) is its collision radius, config.agent_radius by default."""
        if cf.name in self.crazyflies or cf.name in self.obstacles:
            raise InputError(f"a rigid body named {cf.name!r} already exists", where=f"{cf.name}.name")
        r = self.config.agent_radius if radius is None else radius
        if not (isinstance(r, (int, float)) and math.isfinite(r) and r > 0):
            raise InputError(f"expected a positive number, found {radius!r}", where=f"{cf.name}.radius")
        self.radii[cf.name] = float(r)
        if self.radio is not None:
            self.radio.register(cf.radio, cf.receive)
        self.crazyflies[cf.name] = cf
        return cf

    def add_obstacle(self, obstacle: Obstacle) -> Obstacle:
        if obstacle.name in self.obstacles or obstacle.name in self.crazyflies:
            raise InputError(f"a rigid body named {obstacle.name!r} already exists", where=f"obstacles.{obstacle.name}")
        self.obstacles[obstacle.name] = obstacle
        return obstacle

    def step(self) -> list[CrashEvent]:
        """Advance one physics step; returns the crashes detected at the new time."""
        t = self.time
        if self.radio is not None:
            self.radio.deliver_due(t)
        for cf in self.crazyflies.values():
            cf.step(t, self.dt)
        self.step_count += 1
        events = self._detect_crashes(self.time)
        self.crash_events.extend(events)
        return events

    def run_for(self, duration_s: float, on_step: Callable[[World], None] | None = None) -> list[CrashEvent]:
        """Step until `duration_s` more sim seconds have passed, calling `on_step(world)` after each step."""
        end_step = self.step_count + round(duration_s * self.config.physics_hz)
        events: list[CrashEvent] = []
        while self.step_count < end_step:
            events += self.step()
            if on_step is not None:
                on_step(self)
        return events

    def rigid_bodies(self) -> list[BodyPose]:
        """True poses of what motion capture tracks: every drone and every moving obstacle."""
        bodies = [BodyPose(cf.name, (cf.position[0], cf.position[1], cf.position[2]), cf.quaternion) for cf in self.crazyflies.values()]
        t = self.time
        for obstacle in self.obstacles.values():
            if obstacle.moving:
                x, y = obstacle.position(t)
                bodies.append(BodyPose(obstacle.name, (x, y, self.config.obstacle_marker_z), (0.0, 0.0, 0.0, 1.0)))
        return bodies

    def _detect_crashes(self, t: float) -> list[CrashEvent]:
        live = [cf for cf in self.crazyflies.values() if not cf.crashed]
        if not live:
            return []
        r = np.array([self.radii[cf.name] for cf in live])
        pos = np.array([cf.position for cf in live])
        events: list[CrashEvent] = []
        hit: set[int] = set()
        if len(live) > 1:
            # squared distances against squared contact distances first: at 480 steps a second nearly every
            # step has no pair in contact, and the norms, the airborne test and the pair loop are then skipped
            diff = pos[:, None, :] - pos[None, :, :]
            squared = np.einsum("ijk,ijk->ij", diff, diff)
            contact = r[:, None] + r[None, :]
            pairs = _pairs(len(live))
            if ((squared < contact * contact) & pairs).any():
                dist = np.sqrt(squared)
                airborne = np.array([cf.airborne for cf in live])
                close = (dist < contact) & (airborne[:, None] | airborne[None, :]) & pairs
                for i, j in zip(*np.nonzero(close)):
                    events.append(CrashEvent(t, "drone-drone", live[i].name, live[j].name, float(dist[i, j])))
                    hit.update((int(i), int(j)))
        if self.obstacles:
            obstacles = list(self.obstacles.values())
            centres = np.array([o.position(t) for o in obstacles])
            radii = np.array([o.radius for o in obstacles])
            dist = np.linalg.norm(pos[:, None, :2] - centres[None, :, :], axis=-1)
            for i, k in zip(*np.nonzero(dist < r[:, None] + radii[None, :])):
                events.append(CrashEvent(t, "drone-obstacle", live[i].name, obstacles[k].name, float(dist[i, k])))
                hit.add(int(i))
        for i in hit:
            live[i].crash()
        return events
