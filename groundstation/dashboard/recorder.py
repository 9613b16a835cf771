"""The dashboard's bus side: subscribe to everything, enqueue, and log to rerun on one thread.

    recorder = Recorder(rec, mission=mission)          # rec: a rerun.RecordingStream with its sinks set
    recorder.attach(session)                           # declares the subscribers (it never publishes)
    recorder.start()
    ...
    recorder.stop()                                    # drains what is queued, logs the last frame

zenoh callbacks only decode (groundstation.bus.subscriber drops malformed payloads) and put into a
bounded FrameQueue; the logging thread drains it. Under load the queue drops the oldest frames
(states, plans, setpoints, tracks, stats), never events, phases or patterns, and the drops show in
the text log (log/dashboard) and in telemetry/dashboard/dropped_frames.

Every entity is logged on the "sim_time" timeline at the stamp its payload carries, on the sim's clock
(in wall-clock runs the sequencer's and the workers' Unix stamps are put on it: mission_clock), so a
recording of a lockstep run does not depend on machine load; rerun adds log_time (wall clock) by itself.
The derived drawings and metrics (pattern outline of a moving pattern, unoccupied cells, neighbour
links, obstacle predictions, coverage, uniformity, pattern score, min separation, agents alive) are
drawn once per frame: frame k holds the states stamped in [k, k+1) x refresh_s, and is drawn at the
newest stamp in it, from each drone's state at that stamp, once every drone's states have moved past it
(or states two frames later arrive, so that a drone gone silent holds nothing up). zenoh keeps the order
of one key's samples but not across keys (different drones), so the frame is taken from stamps, not from
arrival order.
"""

from __future__ import annotations

import logging
import threading
import time
from collections import deque
from collections.abc import Callable
from typing import Any

import numpy as np
import rerun as rr
import torch
import zenoh

from groundstation.bus import keys
from groundstation.bus.payloads import (DroneState, Event, ObstacleTracks, PatternUpdate, PhaseUpdate, Plan, RadioStats,
                                        Setpoint, StatusReport)
from groundstation.bus.subscriber import LivelinessWatcher, Subscription, subscribe
from groundstation.dashboard import geometry, scene
from groundstation.dashboard.blueprint import SIM_TIME, build_blueprint
from groundstation.dashboard.frame_queue import FrameQueue
from groundstation.dashboard.mission_clock import MissionClock
from groundstation.dashboard.settings import DrawSettings
from groundstation.dashboard.swarm_state import SwarmState
from groundstation.metrics import min_separation
from groundstation.mission.schema import Mission
from groundstation.planner import PlannerConfig
from groundstation.runtime.formation import (base_pattern, check_update, formation_figures, pattern_update,
                                             region_at)
from groundstation.runtime.worker_core import Predictor, SwarmInfo

log = logging.getLogger("groundstation.dashboard")

# key -> (payload type, kind); kinds in MUST_KEEP are never dropped by the queue
SUBSCRIPTIONS: tuple[tuple[str, type, str], ...] = (
    (keys.ALL_STATES, DroneState, "state"),
    (keys.ALL_PLANS, Plan, "plan"),
    (keys.ALL_SETPOINTS, Setpoint, "setpoint"),
    (keys.OBSTACLE_TRACKS, ObstacleTracks, "tracks"),
    (keys.MISSION_PATTERN, PatternUpdate, "pattern"),
    (keys.MISSION_PHASE, PhaseUpdate, "phase"),
    (keys.EVENTS, Event, "event"),
    (keys.RADIO_STATS, RadioStats, "radio"),
    (keys.STATUS, StatusReport, "status"),
)
MUST_KEEP = frozenset({"pattern", "phase", "event", "sequencer_up"})
DROP_REPORT_PERIOD_S = 1.0  # wall clock between two "dropped frames" notices
MISSION_RETRY_S = 2.0  # wall clock between two queries of mission/file
FLUSH_TIMEOUT_S = 2.0
STOP_DRAIN_S = 3.0  # wall clock a stopping recorder keeps logging its backlog; then it drops the frames left
DRAIN_BATCH = 256  # items taken from the queue at a time (the stop deadline is checked between batches)
REDRAW_FRAMES = 32  # frames kept to be drawn again when a pattern stamped before them arrives after them


def set_sim_time(rec: rr.RecordingStream, t_s: float) -> None:
    """Put the stream at mission time t_s on the sim_time timeline (seconds on the sim's clock)."""
    rec.set_time(SIM_TIME, duration=t_s)


def _predictor(mission: Mission | None) -> Predictor:
    """The workers' predictor of the mission's drones (their planner settings and neighbour model), on the CPU."""
    if mission is None:
        return Predictor(PlannerConfig(), torch.device("cpu"), torch.float64)
    return Predictor.for_mission(PlannerConfig.from_mapping(mission.planner), mission, torch.device("cpu"))


class Recorder:
    """Bus payloads -> rerun entities (docs/dashboard.md lists them), on a logging thread of its own.

    mission: known up front (--mission), or later from `fetch_mission` (e.g. a query of mission/file),
    tried when the sequencer's token gs/alive/sequencer appears and again (at most every
    MISSION_RETRY_S) on its phase or pattern payloads, never on zenoh's thread. fetch_status (e.g. a query of gs/cmd/status) tells a dashboard that attaches
    in the middle of a phase which one it is, so that it draws that phase's pattern (rebuilt from
    the mission) until the sequencer's next mission/pattern. capacity: frames the queue holds
    before it drops the oldest.
    """

    def __init__(self, rec: rr.RecordingStream, *, mission: Mission | None = None, capacity: int = 4096,
                 fetch_mission: Callable[[], Mission | None] | None = None,
                 fetch_status: Callable[[], StatusReport | None] | None = None,
                 unix: Callable[[], float] = time.time) -> None:
        self.rec = rec
        self.clock = MissionClock(unix)
        self.queue = FrameQueue(capacity)
        self.fetch_mission = fetch_mission
        self.fetch_status = fetch_status
        self.mission: Mission | None = None
        self.settings = DrawSettings()
        self.predictor = _predictor(None)  # how the workers predict each other, for the neighbour links
        self.share_plans: dict[str, bool] = {}  # group -> whether its members read each other's plans
        self.swarm = SwarmState()
        self.logged: dict[str, int] = {}
        self.errors: dict[str, int] = {}
        self._subscriptions: list[Subscription] = []
        self._watchers: list[LivelinessWatcher] = []
        self._thread: threading.Thread | None = None
        self._stopping = threading.Event()
        self._progress = threading.Condition()
        self._styled: set[str] = set()
        self._frame_s: float | None = None        # frame length, fixed by the first state
        self._next_frame: int | None = None       # the oldest frame not drawn yet
        self._frame_stamps: dict[int, float] = {}  # pending frame -> newest state stamp in it
        self._newest_state = -float("inf")
        self._drawn_frames: deque[float] = deque(maxlen=REDRAW_FRAMES)  # stamps of the last frames drawn
        self._tracks_drawn: ObstacleTracks | None = None
        self._reported_drops = 0
        self._last_drop_report = -float("inf")
        self._last_mission_try = -float("inf")
        if mission is not None:
            self._take_mission(mission, send_blueprint=False)

    # --- zenoh side (any thread) ---------------------------------------------------------------------

    def attach(self, session: zenoh.Session) -> None:
        """Subscribe to every key the dashboard draws, and watch the sequencer's liveliness token (when it
        appears, also for a sequencer that was up before: the mission and the current phase are fetched).
        It declares nothing else on the bus."""
        for key, payload_type, kind in SUBSCRIPTIONS:
            self._subscriptions.append(subscribe(session, key, payload_type,
                                                 lambda _key, payload, kind=kind: self.enqueue(kind, payload),
                                                 logger=log))
        self._watchers.append(LivelinessWatcher(
            session, keys.process_alive("sequencer"),
            lambda key, up: up and self.queue.put(("sequencer_up", key), droppable=False), logger=log))

    def enqueue(self, kind: str, payload: Any) -> None:
        """What a subscription does with a decoded payload (also for feeding the recorder without a bus)."""
        if kind == "state":  # as it arrives, not when the logging thread gets to it: the clocks' pairing
            self.clock.heard(payload.stamp_s)
        self.queue.put((kind, payload), droppable=kind not in MUST_KEEP)

    def detach(self) -> None:
        for sub in self._subscriptions:
            sub.undeclare()
        for watcher in self._watchers:
            watcher.undeclare()
        self._subscriptions.clear()
        self._watchers.clear()

    @property
    def malformed(self) -> int:
        """Payloads the subscriptions dropped because they did not decode."""
        return sum(sum(s.dropped.values()) for s in self._subscriptions)

    # --- lifecycle --------------------------------------------------------------------------------------

    def start(self) -> None:
        self.rec.log(scene.WORLD, rr.ViewCoordinates.RIGHT_HAND_Z_UP, static=True)
        if self.mission is not None:
            self._log_static_world()
        self._thread = threading.Thread(target=self._run, name="dashboard-logger", daemon=True)
        self._thread.start()

    def stop(self, timeout: float = 10.0) -> None:
        """Stop: log what is queued (for at most STOP_DRAIN_S, then only events, phases and patterns: the
        frames left are dropped and counted), draw the last frames, flush the stream."""
        self._stopping.set()
        self.queue.close()
        if self._thread is not None:
            self._thread.join(timeout)
        self.rec.flush(timeout_sec=FLUSH_TIMEOUT_S)

    def wait_for(self, predicate: Callable[[dict[str, int]], bool], timeout: float) -> bool:
        """Block until predicate(logged counts per kind) holds after a batch was logged, or timeout s pass."""
        with self._progress:
            return self._progress.wait_for(lambda: predicate(dict(self.logged)), timeout)

    def _run(self) -> None:
        drain_until = None
        while True:
            stopping = self._stopping.is_set()
            if stopping and drain_until is None:
                drain_until = time.monotonic() + STOP_DRAIN_S
            if drain_until is not None and time.monotonic() > drain_until:
                self.queue.discard_droppable()  # detaching must be quick: the backlog's frames go, counted
            items = self.queue.drain(timeout=0.25, limit=DRAIN_BATCH)
            for kind, payload in items:
                self._handle(kind, payload)
            if stopping and not items:
                break
            self._report_drops(force=False)
        self._guarded("frame", lambda: self._draw_frames(final=True))
        self._report_drops(force=True)
        with self._progress:
            self._progress.notify_all()

    def _handle(self, kind: str, payload: Any) -> None:
        if self._guarded(kind, lambda: getattr(self, f"_on_{kind}")(self.clock.place(kind, payload))):
            with self._progress:
                self.logged[kind] = self.logged.get(kind, 0) + 1
                self._progress.notify_all()

    def _guarded(self, kind: str, action: Callable[[], None]) -> bool:
        """Run action; a failure (a payload that decodes but cannot be drawn) is counted, reported once per
        kind in log/dashboard, and never stops the logging thread."""
        try:
            action()
            return True
        except Exception:
            self.errors[kind] = self.errors.get(kind, 0) + 1
            if self.errors[kind] == 1:
                log.exception("cannot draw a %s (further failures are only counted)", kind)
                self._text(scene.LOG_DASHBOARD, rr.TextLog(f"cannot draw a {kind}; see the dashboard's log",
                                                           level=rr.TextLogLevel.ERROR))
            return False

    # --- mission ------------------------------------------------------------------------------------

    def _take_mission(self, mission: Mission, *, send_blueprint: bool) -> None:
        self.mission = mission
        self.settings = DrawSettings.from_mission(mission)
        self.predictor = _predictor(mission)
        self.share_plans = SwarmInfo.of(mission).share_plans
        self.swarm.set_mission(mission)
        if send_blueprint:
            self.rec.send_blueprint(build_blueprint(self.settings))
            self._log_static_world()

    def _catch_up(self) -> None:
        """Attached in the middle of a phase (nothing on mission/pattern yet): note it, and draw that phase's
        pattern rebuilt from the mission for the drones alive now (a moving pattern starts where it is
        drawn from then: approximate until the sequencer's next mission/pattern)."""
        if self.fetch_status is None or self.mission is None or self.swarm.patterns:
            return
        report = self.fetch_status()
        index = report.phase_index if report is not None else None
        if index is None or not 0 <= index < len(self.mission.phases) or report.phase != self.mission.phases[index].name:
            return  # not in a phase (waiting, takeoff, landing, done): the sequencer will say more
        alive = {d.name for d in report.drones if d.alive}
        agents = {g: sum(1 for d in self.mission.group_members(g) if d in alive) for g in self.mission.group_names}
        self._text(scene.LOG_PHASE, rr.TextLog(f'attached during phase {index + 1}/{len(self.mission.phases)} '
                                               f'"{report.phase}"', level=rr.TextLogLevel.INFO),
                   self.clock.to_mission(report.stamp_s))
        now_s = self.clock.to_mission(report.stamp_s)
        self._guarded("pattern", lambda: self._on_pattern(
            pattern_update(self.mission, index, agents, start_s=now_s, stamp_s=now_s)))

    def _on_sequencer_up(self, key: str) -> None:
        """The sequencer's token appeared: fetch the mission if still unknown, and catch up with its phase."""
        self._try_fetch_mission(now=True)
        self._catch_up()

    def _try_fetch_mission(self, *, now: bool = False) -> None:
        if self.mission is not None or self.fetch_mission is None:
            return
        wall = time.monotonic()
        if not now and wall - self._last_mission_try < MISSION_RETRY_S:
            return
        self._last_mission_try = wall
        mission = self.fetch_mission()
        if mission is not None:
            self._take_mission(mission, send_blueprint=True)

    def _log_static_world(self) -> None:
        assert self.mission is not None
        s = self.settings
        for path, strips in scene.arena_outline(s.arena, s.floor, s.ceiling):
            self.rec.log(path, strips, static=True)
        cylinders = scene.static_obstacles(self.mission)
        if cylinders is not None:
            self.rec.log(scene.STATIC_OBSTACLES, cylinders, static=True)

    # --- payload handlers (logging thread) ----------------------------------------------------------

    def _on_state(self, state: DroneState) -> None:
        record = self.swarm.apply_state(state)
        set_sim_time(self.rec, state.stamp_s)
        self.rec.log(scene.drone_path(record.name), scene.drone_point(
            record.name, state.position, record.status(self.swarm.floor, state.stamp_s), self.settings.agent_radius))
        if self._frame_s is None:
            self._frame_s = self.settings.refresh_s
        frame = self._frame_of(state.stamp_s)
        if self._next_frame is None:
            self._next_frame = frame
        if frame >= self._next_frame:  # a state of a frame already drawn changes nothing there
            self._frame_stamps[frame] = max(self._frame_stamps.get(frame, -float("inf")), state.stamp_s)
        self._newest_state = max(self._newest_state, state.stamp_s)
        self._draw_frames(final=False)

    def _frame_of(self, t_s: float) -> int:
        assert self._frame_s is not None
        return int(t_s / self._frame_s + 1e-6)

    def _draw_frames(self, *, final: bool) -> None:
        """Draw every pending frame that is complete (all of them when final), oldest first."""
        while self._frame_stamps:
            frame = self._next_frame
            if frame not in self._frame_stamps:  # no state stamped in this frame: skip the gap
                self._next_frame = min(self._frame_stamps)
                continue
            end = (frame + 1) * self._frame_s
            reporting = [r.state for r in self.swarm.drones.values() if r.state is not None]
            complete = (final or all(s.stamp_s >= end - 1e-9 for s in reporting)
                        or self._newest_state >= end + 2 * self._frame_s - 1e-9)
            if not complete:
                return
            stamp = self._frame_stamps.pop(frame)
            self._refresh(stamp)
            self._drawn_frames.append(stamp)
            self._next_frame = frame + 1

    def _on_plan(self, plan: Plan) -> None:
        record = self.swarm.apply_plan(plan)
        set_sim_time(self.rec, plan.stamp_s)
        self.rec.log(scene.plan_path(plan.drone), scene.plan_strip(plan, record.status(self.swarm.floor, plan.stamp_s)))
        self._scalar(scene.planner_rate_path(plan.drone), plan.planner_hz, name=plan.drone)

    def _on_setpoint(self, setpoint: Setpoint) -> None:
        self.swarm.apply_setpoint(setpoint)
        set_sim_time(self.rec, setpoint.stamp_s)
        # the time its worker took to plan it and the CPU time in that (wall-clock mode; None in lockstep, and
        # nothing is logged): the gap between the two is the planning thread's wait for a core
        self._scalar(scene.planning_time_path(setpoint.drone), setpoint.planning_ms, name=setpoint.drone)
        self._scalar(scene.planning_time_path(setpoint.drone, "planning_cpu_ms"), setpoint.planning_cpu_ms,
                     name=setpoint.drone)

    def _on_tracks(self, tracks: ObstacleTracks) -> None:
        self.swarm.apply_tracks(tracks)

    def _on_pattern(self, pattern: PatternUpdate) -> None:
        # only a pattern that builds enters the swarm's state, and once the arena is known one near it (its grid
        # stays small), as a worker checks it
        if self.mission is not None:
            check_update(pattern, self.mission.arena.box)
        else:
            for group in pattern.groups.values():
                base_pattern(group)
        self.swarm.apply_pattern(pattern)
        self._try_fetch_mission()
        self._draw_patterns(pattern.stamp_s, outline_all=True)
        set_sim_time(self.rec, pattern.stamp_s)
        self._scalar(scene.AGENTS_ALIVE, sum(g.agents for g in pattern.groups.values()), name="agents alive")
        # frames stamped after it may have been drawn with the pattern before (zenoh does not order samples
        # across keys): draw them again; logged later, the new rows are what the viewer shows
        for stamp in [t for t in self._drawn_frames if t >= pattern.stamp_s - 1e-9]:
            self._refresh(stamp)

    def _on_phase(self, phase: PhaseUpdate) -> None:
        self._try_fetch_mission()
        self._text(scene.LOG_PHASE, scene.phase_text(phase), phase.started_s)

    def _on_event(self, event: Event) -> None:
        record = self.swarm.apply_event(event)
        self._text(scene.LOG_EVENTS, scene.event_text(event), event.stamp_s)
        if record is None or record.state is None:
            return
        # The colour changes at the event's stamp. States stamped later may have been drawn already (zenoh
        # does not order samples across keys): recolour those rows too, so that arrival order does not matter.
        path = scene.drone_path(record.name)
        for t_s in [event.stamp_s] + [s.stamp_s for s in record.history if s.stamp_s > event.stamp_s]:
            set_sim_time(self.rec, t_s)
            self.rec.log(path, scene.drone_recolour(record.status(self.swarm.floor, t_s)))

    def _on_radio(self, stats: RadioStats) -> None:
        set_sim_time(self.rec, stats.stamp_s)
        self._scalar(scene.link_path("budget_used", stats.radio), stats.budget_used, name=stats.radio)
        for link in stats.links:
            self._scalar(scene.link_path("ack_rate", link.drone), link.ack_rate, name=link.drone)
            self._scalar(scene.link_path("latency_ms", link.drone), link.latency_ms_mean, name=link.drone)

    def _on_status(self, status: StatusReport) -> None:
        per_worker: dict[str, list[tuple[float | None, float | None]]] = {}
        for drone in status.drones:
            if drone.worker is not None:
                per_worker.setdefault(drone.worker, []).append((drone.planner_hz, drone.latency_ms))
        set_sim_time(self.rec, status.stamp_s)
        for worker, rows in per_worker.items():
            for column, quantity in ((0, "rate_hz"), (1, "latency_ms")):
                values = [row[column] for row in rows if row[column] is not None]
                if values:
                    self._scalar(scene.worker_path(worker, quantity), float(np.mean(values)), name=f"{worker} {quantity}")

    # --- derived drawings, once per frame ------------------------------------------------------------

    def _refresh(self, t_s: float) -> None:
        """The derived drawings and metrics of the frame drawn at mission time t_s, from the states then."""
        set_sim_time(self.rec, t_s)
        flying = self.swarm.flying(t_s=t_s)
        positions = self.swarm.positions(flying, t_s)
        self._draw_patterns(t_s, outline_all=False)
        self._formation_metrics(t_s)
        if len(flying) >= 2:
            pairs = geometry.neighbour_pairs([r.state_at(t_s) for r in flying], [r.group for r in flying],
                                             [r.plan_before(t_s) for r in flying], t_s, self.predictor,
                                             self.share_plans)
            self.rec.log(scene.LINKS, scene.links(positions, pairs))
            separation = float(min_separation(torch.as_tensor(positions[:, :2])))
            self._scalar(scene.MIN_SEPARATION, separation, name="min separation (m)")
        else:
            self.rec.log(scene.LINKS, rr.Clear(recursive=False))
        for status, count in self.swarm.status_counts(t_s).items():
            self._scalar(scene.status_count_path(status), count, name=status, colour=scene.STATE_COLOURS[status])
        pattern = self.swarm.pattern_at(t_s)
        if pattern is not None:
            self._scalar(scene.AGENTS_ALIVE, sum(g.agents for g in pattern.groups.values()), name="agents alive")
        tracks = self.swarm.tracks_at(t_s)
        if tracks is not None and tracks is not self._tracks_drawn:
            s = self.settings
            for path, archetype in scene.obstacle_tracks(tracks, s.horizon, s.dt_s, s.flight_height):
                self.rec.log(path, archetype)
            self._tracks_drawn = tracks
        self._scalar(scene.DROPPED_FRAMES, self.queue.dropped, name="dropped frames")
        self._scalar(scene.QUEUE_DEPTH, len(self.queue), name="queue depth")

    def _draw_patterns(self, t_s: float, *, outline_all: bool) -> None:
        """Outline (when new, or moving) and unoccupied cells of each group's pattern at mission time t_s."""
        pattern = self.swarm.pattern_at(t_s)
        if pattern is None:
            return
        s = self.settings
        set_sim_time(self.rec, t_s)
        occupants = self.swarm.positions(self.swarm.flying(t_s=t_s), t_s)[:, :2]
        for group, gp in pattern.groups.items():
            path = scene.pattern_path(group)
            if outline_all or len(gp.path) > 0:
                self.rec.log(f"{path}/boundary",
                             scene.pattern_outline(geometry.placed_outline(gp, t_s), s.flight_height))
            region = region_at(gp, t_s)
            r_occupy, spacing = s.cells_of(pattern.phase_index)
            cells = geometry.unoccupied_cells(region, occupants, r_occupy, spacing)
            self.rec.log(f"{path}/unoccupied", scene.unoccupied_points(cells, s.flight_height, spacing))

    def _formation_metrics(self, t_s: float) -> None:
        pattern = self.swarm.pattern_at(t_s)
        if pattern is None:
            return
        for group, gp in pattern.groups.items():
            members = self.swarm.flying(group, t_s)
            if not members:
                continue
            try:  # the sequencer's own figures (EVALUATION.md metrics) against the region of that time
                figures = formation_figures(self.swarm.positions(members, t_s), region_at(gp, t_s))
            except ValueError:  # a pattern with no lattice point inside has no metrics
                continue
            for metric in scene.FORMATION_METRICS:
                value = getattr(figures, metric)
                if value is not None:
                    self._scalar(scene.formation_path(group, metric), value, name=f"{metric} ({group})")

    # --- small helpers ------------------------------------------------------------------------------------

    def _scalar(self, path: str, value: float | int | None, *, name: str,
                colour: tuple[int, int, int] | None = None) -> None:
        if value is None:
            return
        if path not in self._styled:
            self.rec.log(path, rr.SeriesLines(names=name, colors=colour), static=True)
            self._styled.add(path)
        self.rec.log(path, rr.Scalars(float(value)))

    def _text(self, path: str, text: rr.TextLog, t_s: float | None = None) -> None:
        t = t_s if t_s is not None else self.swarm.now_s
        if t is not None:
            set_sim_time(self.rec, t)
        self.rec.log(path, text)

    def _report_drops(self, *, force: bool) -> None:
        dropped = self.queue.dropped
        now = time.monotonic()
        if dropped == self._reported_drops or (not force and now - self._last_drop_report < DROP_REPORT_PERIOD_S):
            return
        new, self._reported_drops, self._last_drop_report = dropped - self._reported_drops, dropped, now
        log.warning("dashboard dropped %d frames (total %d)", new, dropped)
        self._text(scene.LOG_DASHBOARD, scene.dropped_text(new, dropped))
        self._scalar(scene.DROPPED_FRAMES, dropped, name="dropped frames")
