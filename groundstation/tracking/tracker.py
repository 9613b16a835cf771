"""The tracker's core: motion-capture frames in, drone states, obstacle tracks and loss events out.

    tracker = Tracker(RoomCatalog.from_mission(mission), TrackingConfig(state_hz=None))
    out = tracker.on_frame(frame)        # TrackerOutput: states, snapshot, tracks, events to publish now
    out = tracker.on_tick(t_k)           # lockstep: every drone's state and the tracks at the frame of t_k

- Drones (the mission's robots): one DroneEstimator each -> DroneState
  (position, velocity, 6x6 covariance, lost).
- Other moving rigid bodies: one constant-velocity UKF each
  (groundstation.prediction.ObstacleTracker, paper eq:ukf_obstacle) ->
  ObstacleTrack (x, y, vx, vy, 4x4 covariance, radius from the mission or
  `default_obstacle_radius`). A track with no pose for `obstacle_timeout_s` is
  dropped. Static obstacles come from the mission (a surveyed map: motion
  capture does not track them) with `static_position_std`.
- obstacles/tracks holds the obstacles; obstacles/<group>/tracks the same plus
  every airborne drone of the other groups, from its drone estimate (the
  groups do not share plans: they see each other only through motion capture).

When: `state_hz` None publishes every drone on every frame; a rate decimates
on mocap time; 0 publishes only on ticks. A drone whose lost flag changes is
published at once with a tracking_lost / tracking_regained event. `on_tick(t)`
publishes, at the first frame at or after t, whatever that frame has not
published yet, so a lockstep worker always finds states stamped t_k. Whenever
any state is published, so is the snapshot (swarm/states): every drone at that
frame, so that a reader keeping only the newest snapshot misses nothing.
"""

from __future__ import annotations

import math
from collections.abc import Iterable
from dataclasses import dataclass, field

import numpy as np

from drivers.mocap_frame import MocapFrame
from groundstation.bus import keys
from groundstation.bus.payloads import DroneState, DroneStates, Event, ObstacleTrack, ObstacleTracks
from groundstation.errors import InputError
from groundstation.prediction import TrackerConfig
from groundstation.prediction.obstacle_tracker import ObstacleTracker
from groundstation.tracking.catalog import RoomCatalog
from groundstation.tracking.drone_estimator import DroneEstimator, EstimatorConfig

_EPS_S = 1e-9
_XY_VXY = [0, 1, 3, 4]  # (x, y, vx, vy) inside a drone's (x, y, z, vx, vy, vz)


@dataclass(frozen=True)
class TrackingConfig:
    """estimator: drones' filter; obstacle: the obstacles' UKF; state_hz: None every frame, 0 ticks only, else Hz;
    obstacle_timeout_s s; default_obstacle_radius m (bodies the mission does not name); static_position_std m;
    airborne_margin_m: a drone higher than floor + this is an obstacle to other groups."""

    estimator: EstimatorConfig = field(default_factory=EstimatorConfig)
    obstacle: TrackerConfig = field(default_factory=TrackerConfig)
    state_hz: float | None = None
    obstacle_timeout_s: float = 2.0
    default_obstacle_radius: float = 0.25
    static_position_std: float = 0.01
    airborne_margin_m: float = 0.1

    def __post_init__(self) -> None:
        if self.state_hz is not None and not (math.isfinite(self.state_hz) and self.state_hz >= 0):
            raise InputError(f"expected a rate >= 0 Hz, found {self.state_hz!r}", where="--state-hz")


@dataclass
class TrackerOutput:
    """What to publish now: states per drone, the snapshot of every drone (with any state), ObstacleTracks per key
    (obstacles/tracks, obstacles/<g>/tracks), events."""

    states: list[DroneState] = field(default_factory=list)
    snapshot: DroneStates | None = None
    tracks: dict[str, ObstacleTracks] = field(default_factory=dict)
    events: list[Event] = field(default_factory=list)

    def __bool__(self) -> bool:
        return bool(self.states or self.tracks or self.events)


class _ObstacleTrack:
    def __init__(self, ukf: ObstacleTracker, t: float) -> None:
        self.ukf = ukf
        self.time = t
        self.last_fix_time = t


class Tracker:
    """Feed it every frame in order (`on_frame`) and, in lockstep, every tick (`on_tick`)."""

    def __init__(self, catalog: RoomCatalog, config: TrackingConfig | None = None) -> None:
        self.catalog = catalog
        self.config = config or TrackingConfig()
        self.drones = {d.name: DroneEstimator(d.name, d.initial_position, self.config.estimator)
                       for d in catalog.drones}
        self.obstacles: dict[str, _ObstacleTrack] = {}
        self.frame: MocapFrame | None = None
        self.frames = 0
        self.stale_frames = 0  # frames not newer than the last one fused, left out
        self._lost = dict.fromkeys(self.drones, False)
        # drone or tracks key -> the fused frame (its count, not its id: a bridge whose ids repeat froze the
        # states) it was last published for
        self._published: dict[str, int] = {}
        self._next_publish_t: float | None = None
        self._pending_tick_t: float | None = None
        self._static = tuple(self._static_track(o.name, o.source.centre, o.radius)
                             for o in catalog.obstacles if not o.moving)
        self._static_names = frozenset(track.id for track in self._static)  # on the map: a mocap sighting adds nothing

    # -- input --------------------------------------------------------------------------------------
    def on_frame(self, frame: MocapFrame) -> TrackerOutput:
        """Fuse one frame (frames older than the last one are ignored) and return what to publish."""
        out = TrackerOutput()
        if self.frame is not None and frame.timestamp <= self.frame.timestamp + _EPS_S:
            self.stale_frames += 1  # the process says so once: a source whose clock went back would freeze tracking
            return out
        self.frame = frame
        self.frames += 1
        t = frame.timestamp
        seen = {b.name: b.position for b in frame.bodies if not b.occluded}
        for name, estimator in self.drones.items():
            estimator.step(t, seen.get(name))
        self._step_obstacles(t, {n: p for n, p in seen.items() if n not in self.drones and n not in self._static_names})
        changed = self._loss_changes(t, out)
        if self._decimation_due(t):
            self._publish_all(out)
        else:
            self._publish_states(changed, out)
        if self._pending_tick_t is not None and t >= self._pending_tick_t - _EPS_S:
            self._pending_tick_t = None
            self._publish_all(out)
        return self._with_snapshot(out)

    def on_silence(self, t: float) -> TrackerOutput:
        """Realtime, and no frame fused for a while (the bridge stopped, or its clock went back): at mocap time t,
        the newest fused frame's plus the wall time since it came, drones with no pose for the loss timeout are
        lost; their states go out flagged, with the events. Frame loss alone would never say so."""
        out = TrackerOutput()
        if self.frame is None or t <= self.frame.timestamp + _EPS_S:
            return out
        self._publish_states(self._loss_changes(t, out), out)
        return self._with_snapshot(out)

    def on_tick(self, t_s: float) -> TrackerOutput:
        """Lockstep tick at t_s: everything at the frame of t_s, now if it has arrived, else with that frame."""
        out = TrackerOutput()
        if self.frame is not None and self.frame.timestamp >= t_s - _EPS_S:
            self._publish_all(out)
        else:
            self._pending_tick_t = t_s
        return self._with_snapshot(out)

    # -- publishing ---------------------------------------------------------------------------------
    def _decimation_due(self, t: float) -> bool:
        hz = self.config.state_hz
        if hz is None:
            return True
        if hz == 0:
            return False
        if self._next_publish_t is None or t >= self._next_publish_t - _EPS_S:
            period = 1.0 / hz
            self._next_publish_t = t + period if self._next_publish_t is None else self._next_publish_t + period
            if self._next_publish_t <= t + _EPS_S:  # far behind (a gap in the frames): restart from now
                self._next_publish_t = t + period
            return True
        return False

    def _publish_states(self, names: Iterable[str], out: TrackerOutput) -> None:
        """These drones' states at the newest fused frame, marked published for it."""
        for name in names:
            out.states.append(self._state(name))
            self._published[name] = self.frames

    def _publish_all(self, out: TrackerOutput) -> None:
        assert self.frame is not None
        fused = self.frames
        self._publish_states([name for name in self.drones if self._published.get(name) != fused], out)
        if self._published.get(keys.OBSTACLE_TRACKS) != fused:
            out.tracks.update(self.tracks())
            self._published[keys.OBSTACLE_TRACKS] = fused

    def _with_snapshot(self, out: TrackerOutput) -> TrackerOutput:
        if out.states:
            assert self.frame is not None
            fresh = {state.drone: state for state in out.states}
            out.snapshot = DroneStates(stamp_s=self.frame.timestamp, frame_id=self.frame.frame,
                                       states=tuple(fresh.get(name) or self._state(name) for name in self.drones))
        return out

    def _state(self, name: str) -> DroneState:
        assert self.frame is not None
        e = self.drones[name]
        return DroneState(drone=name, stamp_s=self.frame.timestamp, frame_id=self.frame.frame, position=e.position,
                          velocity=e.velocity, covariance=e.covariance, lost=self._lost[name])

    def tracks(self) -> dict[str, ObstacleTracks]:
        """obstacles/tracks and obstacles/<group>/tracks at the current frame."""
        assert self.frame is not None
        stamp, fid = self.frame.timestamp, self.frame.frame
        obstacles = list(self._static) + [self._dynamic_track(name, tr) for name, tr in self.obstacles.items()]
        out = {keys.OBSTACLE_TRACKS: ObstacleTracks(stamp_s=stamp, frame_id=fid, tracks=obstacles)}
        floor = self.catalog.floor + self.config.airborne_margin_m
        airborne = {d.name: d for d in self.catalog.drones if self.drones[d.name].position[2] > floor}
        for group in self.catalog.groups:
            others = [self._drone_track(name, info.radius) for name, info in airborne.items() if info.group != group]
            out[keys.group_obstacle_tracks(group)] = ObstacleTracks(stamp_s=stamp, frame_id=fid,
                                                                     tracks=obstacles + others)
        return out

    # -- loss ---------------------------------------------------------------------------------------
    def _loss_changes(self, t: float, out: TrackerOutput) -> list[str]:
        changed = []
        for name, estimator in self.drones.items():
            lost = estimator.lost_at(t)
            if lost == self._lost[name]:
                continue
            self._lost[name] = lost
            changed.append(name)
            gap = t - (estimator.last_fix_time or t)
            if lost:
                out.events.append(Event(kind="tracking_lost", stamp_s=t, source="tracker", drone=name,
                                        message=f"{name}: no motion-capture pose for {gap:.2f} s",
                                        data={"last_pose_s": estimator.last_fix_time}))
            else:
                out.events.append(Event(kind="tracking_regained", stamp_s=t, source="tracker", drone=name,
                                        message=f"{name}: motion capture sees it again"))
        return changed

    # -- obstacles ----------------------------------------------------------------------------------
    def _step_obstacles(self, t: float, fixes: dict[str, tuple[float, float, float] | None]) -> None:
        timeout = self.config.obstacle_timeout_s
        for name in [n for n, track in self.obstacles.items() if t - track.last_fix_time >= timeout]:
            # gone from the room (or out of the volume): stop planning around it; seen again after so long (the
            # frames stopped), it starts afresh below rather than from a prediction over the gap (1e9 s broke the UKF)
            del self.obstacles[name]
        for name, p in fixes.items():
            if name not in self.obstacles and p is not None:
                self.obstacles[name] = _ObstacleTrack(ObstacleTracker(np.array(p[:2]), self.config.obstacle), t)
        for name, track in self.obstacles.items():
            p = fixes.get(name)
            if t > track.time + _EPS_S:
                track.ukf.step(None if p is None else np.array(p[:2]), dt=t - track.time)
                track.time = t
            if p is not None:
                track.last_fix_time = t

    def _radius(self, name: str) -> float:
        info = self.catalog.obstacle(name)
        return info.radius if info is not None else self.config.default_obstacle_radius

    def _dynamic_track(self, name: str, track: _ObstacleTrack) -> ObstacleTrack:
        x, p = track.ukf.state
        return ObstacleTrack(id=name, position=x[:2], velocity=x[2:], covariance=0.5 * (p + p.T),
                             radius=self._radius(name))

    def _static_track(self, name: str, centre: tuple[float, float], radius: float) -> ObstacleTrack:
        s = self.config.static_position_std
        cov = np.diag([s**2, s**2, 1e-6, 1e-6])  # surveyed: still, a centimetre of uncertainty
        return ObstacleTrack(id=name, position=centre, velocity=(0.0, 0.0), covariance=cov, radius=radius)

    def _drone_track(self, name: str, radius: float) -> ObstacleTrack:
        e = self.drones[name]
        cov = e.covariance[np.ix_(_XY_VXY, _XY_VXY)]
        return ObstacleTrack(id=name, position=e.position[:2], velocity=e.velocity[:2], covariance=cov, radius=radius)
