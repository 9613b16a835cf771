"""`gs tracker MISSION`: motion-capture frames -> drone states, obstacle tracks and tracking-loss events.

Subscribes mocap/frame (and sim/clock in lockstep); the pure core is
groundstation.tracking.Tracker. Publishes swarm/states (DroneStates: every drone, what the ground
station's processes read), swarm/<id>/state (DroneState, one topic per drone for other tools),
obstacles/tracks and obstacles/<group>/tracks (ObstacleTracks), gs/events
(tracking_lost / tracking_regained). Publication: in realtime at STATES_PER_CYCLE times the
planner rate (every frame when the mocap is slower; --state-hz sets another rate), and in
lockstep once per tick at the frame of t_k (more often with --state-hz). docs/runtime.md has
the details.
"""

from __future__ import annotations

import time
from dataclasses import dataclass

from drivers.mocap_frame import MocapFrame
from groundstation.bus import keys
from groundstation.bus.payloads import ClockTick
from groundstation.bus.subscriber import subscribe
from groundstation.errors import InputError
from groundstation.mission import Mission, load_mission
from groundstation.prediction import TrackerConfig
from groundstation.processes.common import BusOptions, ProcessRuntime, Publishers, dropped_total, resolve_lockstep
from groundstation.processes.work_queue import WorkQueue
from groundstation.tracking import RoomCatalog
from groundstation.tracking.drone_estimator import EstimatorConfig
from groundstation.tracking.tracker import Tracker, TrackerOutput, TrackingConfig

# Realtime: a worker plans on the first snapshot after its cycle is due, so the snapshot rate bounds how long a
# cycle waits for one (a quarter of its period), not how old the state it plans on is (one hop from its frame).
# Each snapshot wakes every worker and the sequencer (a few hundred us of CPU each on a 2-core machine): at 120 Hz
# the states cost more than they brought.
STATES_PER_CYCLE = 4
# Realtime: no frame fused for this much wall time means the mocap stream stopped (or its clock went back), and every
# drone is marked lost (Tracker.on_silence). Four times the frames' loss timeout: a sim stalled for a moment on a
# loaded machine must not look like it, for the workers leave lost drones out of their neighbours.
SILENCE_S = 1.0


@dataclass(frozen=True)
class TrackerOptions:
    """state_hz: None = the mode's default (realtime: STATES_PER_CYCLE x the planner rate; lockstep: ticks only)."""

    mission: str
    bus: BusOptions
    lockstep: bool | None = None
    state_hz: float | None = None
    log_level: str = "info"


def tracking_config(mission: Mission, lockstep: bool, state_hz: float | None) -> TrackingConfig:
    """The tracker's settings for a mission: filters tuned to its mocap noise and planner step."""
    if state_hz == 0 and not lockstep:
        raise InputError("0 publishes only at lockstep ticks; in realtime give a rate in Hz", where="--state-hz")
    noise = mission.drivers.mocap.noise_std_m
    if state_hz is None and lockstep:
        state_hz = 0.0  # at the ticks only
    elif state_hz is None:
        realtime_hz = STATES_PER_CYCLE * mission.clock.planner_hz
        state_hz = None if realtime_hz >= mission.drivers.mocap.rate_hz else realtime_hz  # None: every frame
    return TrackingConfig(
        estimator=EstimatorConfig(measurement_std=max(noise, 1e-4)),  # a perfect mocap still needs R > 0
        obstacle=TrackerConfig(dt=mission.clock.dt_s, measurement_std=max(noise, 1e-3)),
        state_hz=state_hz,
    )


def run(options: TrackerOptions) -> int:
    mission = load_mission(options.mission)
    lockstep = resolve_lockstep(options.lockstep, mission.clock.mode)
    tracker = Tracker(RoomCatalog.from_mission(mission), tracking_config(mission, lockstep, options.state_hz))
    with ProcessRuntime("tracker", options.bus, log_level=options.log_level) as rt:
        # realtime: behind the sim, only the newest of the queued frames is fused (docs/runtime.md)
        work: WorkQueue[tuple[str, object]] = WorkQueue(None if lockstep else _frames)
        # direct: frames and ticks in the order the sim sent them (the frame of t_k before sim/clock k)
        frames = subscribe(rt.session, keys.MOCAP_FRAME, MocapFrame,  # type: ignore[arg-type]
                           lambda key, frame: work.put(("frame", frame)), direct=True)
        ticks = subscribe(rt.session, keys.SIM_CLOCK, ClockTick, lambda key, tick: work.put(("tick", tick)),
                          direct=True) if lockstep else None
        out = Publishers(rt.session, lockstep=lockstep)
        quiet: set[str] | None = None if lockstep else set()  # realtime: group keys whose last tracks were empty
        rt.announce()
        rt.log.info("tracking %d drones and %d mission obstacles (%s)", len(tracker.drones),
                    len(tracker.catalog.obstacles), "lockstep" if lockstep else "realtime")
        fused_wall = time.monotonic()  # when the newest fused frame came (realtime: a silence is measured from it)
        silence_told = False
        while not rt.stopping:
            for kind, item in work.take(timeout=0.1):
                if kind == "frame":
                    stale, fused = tracker.stale_frames, tracker.frames
                    _publish(out, tracker.on_frame(item), quiet)  # type: ignore[arg-type]
                    if tracker.frames > fused:
                        fused_wall, silence_told = time.monotonic(), False
                    if stale == 0 and tracker.stale_frames == 1:
                        rt.log.warning("mocap frame %d (t=%.3f s) is not newer than the last one fused (t=%.3f s): "
                                       "left out, as every frame until the source's clock passes it (further ones "
                                       "are only counted)", item.frame, item.timestamp,  # type: ignore[attr-defined]
                                       tracker.frame.timestamp)  # type: ignore[union-attr]
                else:
                    _publish(out, tracker.on_tick(item.t_s), quiet)  # type: ignore[attr-defined]
            silent_s = time.monotonic() - fused_wall
            if not lockstep and tracker.frame is not None and silent_s >= SILENCE_S:
                if not silence_told:
                    rt.log.warning("no motion-capture frame fused for %.2f s (the last at t=%.3f s): drones are lost "
                                   "until frames come again", silent_s, tracker.frame.timestamp)
                    silence_told = True
                _publish(out, tracker.on_silence(tracker.frame.timestamp + silent_s), quiet)
        rt.log.info("%d frames fused, %d left out behind newer ones, %d not newer than the last fused; %d malformed "
                    "payloads dropped %s", tracker.frames, work.left_out, tracker.stale_frames,
                    dropped_total(frames, ticks), {**frames.dropped, **(ticks.dropped if ticks else {})})
    return 0


def _frames(item: tuple[str, object]) -> str | None:
    """A newer frame supersedes a queued one; a tick is never superseded."""
    return "frame" if item[0] == "frame" else None


def _publish(out: Publishers, result: TrackerOutput, quiet: set[str] | None) -> None:
    """quiet (realtime): the group keys whose last tracks were empty; an empty list goes out once, not again with
    every frame (a worker without tracks of its group plans with none, and 120 empty messages a second cost the
    tracker and every worker a wake-up each). Lockstep (None): every time, the workers wait for the tick's."""
    for event in result.events:
        out.publish(keys.EVENTS, event)
    if result.snapshot is not None:
        out.publish(keys.STATES, result.snapshot)
    for state in result.states:
        out.publish_if_heard(keys.state(state.drone), state)
    for key, tracks in result.tracks.items():
        if key == keys.OBSTACLE_TRACKS:  # every group's obstacles: for the dashboard and outside tools only
            out.publish_if_heard(key, tracks)
            continue
        if quiet is not None:
            if not tracks.tracks and key in quiet:
                continue
            (quiet.discard if tracks.tracks else quiet.add)(key)
        out.publish(key, tracks)
