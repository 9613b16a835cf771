"""`gs worker`: a planner worker process (docs/runtime.md "Planner workers").

Holds gs/workers/<worker> (liveliness + a queryable answering its WorkerAnnouncement) and takes
assignments on gs/assign/<worker> (dispatch / revoke / query). Drones given with --drone are its own
from the start; without --drone it announces itself and waits to be dispatched. A drone it plans is
active while a phase runs (mission/pattern names its group): then the worker holds swarm/alive/<id>
and streams setpoints for it, planned with GRF-MPPI (groundstation.runtime.worker_core) at the
mission's rate: in realtime on a timer, each cycle on the first motion-capture snapshot after it is due
(so the state is as young as the mocap rate allows); once per sim/clock tick in lockstep (when the
drone's state for that tick has arrived). States (swarm/states) and obstacle tracks arrive at the mocap
rate and are decoded only when a cycle reads them (groundstation.bus.subscriber.LatestSubscriber).
Every cycle publishes, per drone, the plan (swarm/<group>/<id>/plan) and then the setpoint
(swarm/<id>/setpoint): neighbours read the plan before the radio sends the setpoint, and in lockstep
the sim waits for that setpoint.
"""

from __future__ import annotations

import logging
import math
import os
import socket
import threading
import time
import zlib
from collections import Counter, deque
from collections.abc import Sequence
from dataclasses import dataclass

import torch
import zenoh

from groundstation.bus import keys
from groundstation.bus.payloads import (AssignmentReply, AssignmentRequest, ClockTick, DroneState, DroneStates,
                                        GroupPattern, MissionFile, ObstacleTracks, PatternUpdate, Plan, Setpoint,
                                        TickAck, WorkerAnnouncement, WorkerRate)
from groundstation.bus.qos import qos
from groundstation.bus.query import call, serve
from groundstation.bus.subscriber import LatestSubscriber, LivelinessWatcher, Subscription, subscribe, subscribe_latest
from groundstation.errors import InputError
from groundstation.mission import Mission, load_mission, load_mission_text
from groundstation.planner import PlannerConfig
from groundstation.processes.common import BusOptions, ProcessRuntime, resolve_lockstep
from groundstation.processes.work_queue import WorkQueue
from groundstation.runtime.clock_estimate import ClockEstimate
from groundstation.runtime.formation import LOW_HOVER_M, check_update, full_size_update, hold_update
from groundstation.runtime.stages import awaited, plans_for_tick
from groundstation.runtime.worker_core import (BusView, HostedPlanner, Predictor, SwarmInfo, next_height,
                                               planning_problem, setpoints, shared_plans)

RATE_WINDOW = 20  # planning cycles over which planner_hz is measured
RATE_REPORT_S = 0.5  # wall time between two WorkerRate reports (the sequencer's status goes out once a second)
STATE_WAIT_S = 2.0  # lockstep: wall time a tick waits for its states before planning with what is there
MEMBERS_KEPT = 4  # lockstep: ticks of the sequencer's swarm lists kept behind its newest ack
MISSION_FETCH_S = 30.0  # wall time a worker without --mission waits for the sequencer's mission/file


@dataclass(frozen=True)
class WorkerOptions:
    """`gs worker` settings: mission (None: fetched from the sequencer), drones to plan from the start,
    capacity (how many drones it plans at most), its id, the torch device, clock override."""

    mission: str | None
    drones: tuple[str, ...]
    capacity: int
    worker_id: str | None
    device: str
    bus: BusOptions
    lockstep: bool | None = None
    samples: int | None = None  # overrides of the mission's planner.samples / planner.horizon
    horizon: int | None = None
    phase: float = 0.0  # realtime: cycles start at this fraction of the period on the wall clock's grid
    log_level: str = "info"


def default_worker_id(drones: Sequence[str]) -> str:
    """w-<first drone> for a worker given drones, else w-<host>-<pid> (unique on a machine)."""
    if drones:
        return f"w-{drones[0]}"
    host = "".join(c if c.isalnum() else "-" for c in socket.gethostname())[:24] or "host"
    return f"w-{host}-{os.getpid()}"


class Worker:
    """The worker's bus state and its planning loop. Callbacks run on zenoh's threads; planning on the main one."""

    def __init__(self, rt: ProcessRuntime, mission: Mission, options: WorkerOptions, worker_id: str) -> None:
        self.rt, self.mission, self.options, self.name = rt, mission, options, worker_id
        self.log = logging.getLogger(f"gs.worker.{worker_id}")
        self.session: zenoh.Session = rt.session
        self.lockstep = resolve_lockstep(options.lockstep, mission.clock.mode)
        self.info = SwarmInfo.of(mission)
        overrides = {k: v for k, v in (("samples", options.samples), ("horizon", options.horizon)) if v is not None}
        cfg = PlannerConfig.from_mapping(mission.planner, where="planner")
        # workers must not draw the same samples: each seeds its sampler from the mission's seed and its name
        cfg = cfg.with_(device=options.device, seed=cfg.seed + zlib.crc32(worker_id.encode()), **overrides)
        self.cfg = cfg
        self.phase_cfgs = cfg.for_phases([phase.planner for phase in mission.phases])  # a phase's own gains
        self.device = torch.device(options.device)
        self.predictor = Predictor.for_mission(cfg, mission, self.device)
        self.planner = HostedPlanner(cfg, self.device)
        # lock guards the data and is never held across a zenoh call: the direct subscribers take it on zenoh's
        # network thread, and a put that blocks (lockstep QoS) while they wait for it would stall the link.
        # control serialises what changes who streams (assignments, tokens, subscriptions) with the publishing
        # of a cycle, so that a revoke's reply means no further setpoint for the drone.
        self.lock = threading.Lock()
        self.control = threading.Lock()
        self.hosted: list[str] = [d for d in mission.drone_names if d in options.drones]
        self.epoch = 0
        self.states: dict[str, DroneState] = {}
        self.plans: dict[str, Plan] = {}
        self.earlier_plans: dict[str, Plan] = {}  # drone -> the plan before its newest (plans_for_tick)
        self.plans_received: Counter[str] = Counter()  # plan key -> plans heard on it by closed subscriptions
        self.tracks: dict[str, ObstacleTracks] = {}  # group -> obstacles/<group>/tracks
        self.pattern: PatternUpdate | None = None
        self.previous_pattern: PatternUpdate | None = None  # the newest stamped before it (_pattern_of)
        self.ticks: WorkQueue[ClockTick] = WorkQueue(supersedes=lambda _tick: "tick")  # behind: the newest tick only
        self.sequencer_done = -1  # the newest lockstep tick the sequencer has stepped (sequencer/ack)
        self.members: dict[int, frozenset[str]] = {}  # lockstep tick -> the drones in the swarm (sequencer/ack)
        self.sensed = ClockEstimate()  # now on the clock of the states and tracks (heard when decoded)
        self.state_arrived = threading.Condition(self.lock)
        self.tokens: dict[str, zenoh.LivelinessToken] = {}
        self.publishers: dict[str, zenoh.Publisher] = {}
        # group -> its plans, newest per drone, decoded when a cycle uses them (not its own: kept from planning)
        self.plan_subs: dict[str, tuple[Subscription, LatestSubscriber[Plan]]] = {}
        self.cycle = 0
        self.heights: dict[str, float] = {}  # drone -> z of its last setpoint
        self.landing: dict[str, GroupPattern] = {}  # drone told to land -> the disc it holds while it descends
        self.to_land: set[str] = set()  # told to land, its disc not placed yet (the next cycle places it)
        self.warmed: tuple[str, ...] = ()  # the hosted drones the planner was warmed up for (_warm_up)
        self.cycle_times: deque[float] = deque(maxlen=RATE_WINDOW)
        self.rate_reported = -math.inf  # the cycle time (as in cycle_times) of the last WorkerRate
        self.started_s = time.time()

    # -- bus wiring -------------------------------------------------------------------------------
    def wire(self) -> None:
        s = self.session
        # direct: the handlers only store, on zenoh's network thread, in arrival order, so that a neighbour's
        # plan of tick k-1 is in hand when tick k is (it was sent before the setpoint the sim waited for)
        states, self.newest_states = subscribe_latest(s, keys.STATES, DroneStates, lambda _k: self._wake(),
                                                      logger=self.log, direct=True)
        tracks, self.newest_tracks = subscribe_latest(s, keys.ALL_GROUP_OBSTACLE_TRACKS, ObstacleTracks,
                                                      lambda _k: self._wake(), logger=self.log, direct=True)
        self.subs = [states, tracks,
                     subscribe(s, keys.MISSION_PATTERN, PatternUpdate, self._on_pattern, logger=self.log, direct=True)]
        if self.lockstep:
            self.subs += [subscribe(s, keys.SIM_CLOCK, ClockTick, lambda _k, tick: self.ticks.put(tick),
                                    logger=self.log, direct=True),
                          subscribe(s, keys.SEQUENCER_ACK, TickAck, self._on_sequencer_ack, logger=self.log,
                                    direct=True)]
        self.sequencer = LivelinessWatcher(s, keys.process_alive("sequencer"), lambda _k, _up: self._wake(),
                                           logger=self.log)
        # a drone leaving the swarm wakes a lockstep cycle waiting for its plan (_states_ready)
        self.swarm = LivelinessWatcher(s, keys.ALL_ALIVE, lambda _k, _up: self._wake(), logger=self.log)
        with self.control:
            self._follow_groups()
        self.queryables = [
            serve(s, keys.assignment(self.name), AssignmentRequest, self._on_assignment, logger=self.log),
            serve(s, keys.worker(self.name), None, lambda _k, _r: self._announcement(), logger=self.log),
        ]
        self.worker_token = s.liveliness().declare_token(keys.worker(self.name))
        self.rt.on_exit(self._unwire)
        self.log.info("worker %s ready (%s, capacity %d, %s, drones: %s)", self.name, self.options.device,
                      self.options.capacity, "lockstep" if self.lockstep else "realtime",
                      ", ".join(self.hosted) or "none yet")

    def _unwire(self) -> None:
        with self.lock:
            received = sorted((self.plans_received + self._plans_heard()).items())
        self.log.info("plans received: %s", ", ".join(f"{key} x{n}" for key, n in received) or "none")
        with self.control:
            with self.lock:
                self.hosted.clear()
            self._sync_tokens()
        # everything undeclared before the session closes: zenoh objects left to the garbage collector at
        # interpreter exit can hang it
        plan_subs = [sub for sub, _ in self.plan_subs.values()]
        for entity in (self.worker_token, *self.queryables, *self.subs, *plan_subs, self.swarm, self.sequencer,
                       *self.publishers.values()):
            entity.undeclare()

    def _on_sequencer_ack(self, _key: str, ack: TickAck) -> None:
        with self.state_arrived:
            self.sequencer_done = max(self.sequencer_done, ack.tick)
            self.members[ack.tick] = frozenset(ack.drones)
            for tick in [t for t in self.members if t < ack.tick - MEMBERS_KEPT]:
                del self.members[tick]
            self.state_arrived.notify_all()

    def _wake(self) -> None:
        with self.state_arrived:
            self.state_arrived.notify_all()

    def _refresh(self) -> None:
        """Take in the newest snapshot, the hosted groups' tracks and the neighbours' plans (decoding them only
        now). Holds the lock."""
        snapshot = self.newest_states.latest().get(keys.STATES)
        if snapshot is not None:
            self.states.update((state.drone, state) for state in snapshot.states)
            self.sensed.heard(snapshot.stamp_s)
        groups = {self.info.group_of[d] for d in self.hosted}
        for key, tracks in self.newest_tracks.latest(lambda k: keys.group_of_obstacle_tracks(k) in groups).items():
            self.tracks[keys.group_of_obstacle_tracks(key)] = tracks
            self.sensed.heard(tracks.stamp_s)
        hosted = set(self.hosted)
        for _, newest in self.plan_subs.values():
            for plans in newest.news(lambda k: keys.owner_of_plan(k)[1] not in hosted).values():
                for plan in plans:
                    if plan.drone in self.plans:
                        self.earlier_plans[plan.drone] = self.plans[plan.drone]
                    self.plans[plan.drone] = plan

    def _plans_heard(self) -> Counter[str]:
        """Plans heard by the open plan subscriptions, per key (the worker's own included)."""
        heard: Counter[str] = Counter()
        for _, newest in self.plan_subs.values():
            heard.update(newest.counts()["received"])
        return heard

    def _on_pattern(self, _key: str, update: PatternUpdate) -> None:
        check_update(update, self.mission.arena.box)  # PayloadError: the subscriber drops it, counts and logs it
        with self.lock:
            if self.pattern is not None and self.pattern.stamp_s < update.stamp_s:
                # a rescale publishes one pattern per drone lost, all stamped alike: keep the last one before them
                self.previous_pattern = self.pattern
            self.pattern = update
        self._wake()  # a lockstep cycle waiting for the sequencer may now have tokens to declare (run_lockstep)
        self.log.info("pattern of phase %s (%s)", update.phase_name,
                      ", ".join(f"{g}: {p.agents} drones, scale {p.scale:.2f}" for g, p in update.groups.items()))

    def _announcement(self) -> WorkerAnnouncement:
        with self.lock:
            drones = tuple(self.hosted)
        return WorkerAnnouncement(worker=self.name, host=socket.gethostname(), pid=os.getpid(),
                                  capacity=self.options.capacity, device=str(self.device), started_s=self.started_s,
                                  drones=drones)

    def _on_assignment(self, _key: str, request: AssignmentRequest) -> AssignmentReply:
        with self.control:
            with self.lock:
                reply = self._assign(request)
            self._follow_groups()
            self._sync_tokens()
        self.log.info("%s %s (epoch %d): %s", request.action, ", ".join(request.drones) or "-", request.epoch,
                      reply.message)
        return reply

    def _assign(self, request: AssignmentRequest) -> AssignmentReply:
        def answer(ok: bool, message: str) -> AssignmentReply:
            return AssignmentReply(worker=self.name, ok=ok, drones=tuple(self.hosted), epoch=self.epoch,
                                   message=message)

        if request.action == "query":
            return answer(True, "no change")
        if request.mission != self.mission.name:
            return answer(False, f"this worker runs mission {self.mission.name!r}, not {request.mission!r}")
        if request.epoch < self.epoch:
            return answer(False, f"stale request: epoch {request.epoch} < {self.epoch}")
        unknown = [d for d in request.drones if d not in self.info.group_of]
        if unknown:
            return answer(False, f"not drones of mission {self.mission.name}: {', '.join(unknown)}")
        if request.action == "revoke":
            self.epoch = request.epoch
            self.hosted = [d for d in self.hosted if d not in request.drones]
            for d in request.drones:
                self.plans.pop(d, None)
                self.earlier_plans.pop(d, None)
                self.heights.pop(d, None)
                self.landing.pop(d, None)
                self.to_land.discard(d)
            return answer(True, "revoked")
        if request.action == "land":
            self._refresh()
            missing = [d for d in request.drones if d not in self.hosted or d not in self.states]
            if missing:
                return answer(False, f"cannot land what it does not plan: {', '.join(missing)}")
            self.epoch = request.epoch
            self.to_land.update(request.drones)
            return answer(True, "landing")
        wanted = [d for d in request.drones if d not in self.hosted]
        if len(self.hosted) + len(wanted) > self.options.capacity:
            return answer(False, f"over capacity: plans {len(self.hosted)} of {self.options.capacity}, "
                                 f"asked for {len(wanted)} more")
        self.epoch = request.epoch
        order = self.mission.drone_names
        self.hosted = sorted(self.hosted + wanted, key=order.index)
        return answer(True, "dispatched")

    def _follow_groups(self) -> None:
        """Subscribe to the plans of every sharing group a hosted drone belongs to (only those). Holds control."""
        with self.lock:
            groups = {self.info.group_of[d] for d in self.hosted if self.info.share_plans[self.info.group_of[d]]}
        for group in groups - set(self.plan_subs):
            # the last two per drone: a lockstep tick may plan on a neighbour's plan of the tick before it, which
            # the neighbour's plan of this tick may already have followed (plans_for_tick)
            self.plan_subs[group] = subscribe_latest(self.session, keys.group_plans(group), Plan,
                                                     lambda _k: self._wake(), logger=self.log, direct=True, keep=2)
        for group in set(self.plan_subs) - groups:
            sub, newest = self.plan_subs.pop(group)
            sub.undeclare()
            with self.lock:
                self.plans_received.update(newest.counts()["received"])

    # -- which drones stream ----------------------------------------------------------------------
    def _active(self) -> list[str]:
        """Hosted drones with a state and something to form: their group's pattern (a phase runs) or their
        landing disc (placed or to be placed by the next cycle). Holds the lock."""
        self._refresh()
        groups = self.pattern.groups if self.pattern is not None else {}
        return [d for d in self.hosted if d in self.states
                and (d in self.landing or d in self.to_land or self.info.group_of[d] in groups)]

    def _sync_tokens(self) -> None:
        """swarm/alive/<id> held exactly for the hosted drones that stream setpoints. Holds control."""
        with self.lock:
            active = set(self._active())
        for drone in set(self.tokens) - active:
            self.tokens.pop(drone).undeclare()
        for drone in active - set(self.tokens):
            self.tokens[drone] = self.session.liveliness().declare_token(keys.alive(drone))

    def _publisher(self, key: str) -> zenoh.Publisher:
        if key not in self.publishers:
            self.publishers[key] = self.session.declare_publisher(key, **qos(key, lockstep=self.lockstep).kwargs())
        return self.publishers[key]

    # -- planning ---------------------------------------------------------------------------------
    def plan_cycle(self, tick: ClockTick | None, due_s: float | None = None) -> None:
        """Plan every active drone once and publish its plan and its setpoint (the order: _plan_and_publish).

        due_s (realtime): when the cycle was due on the Unix-time grid, which its rate is measured on."""
        with self.control:
            self._sync_tokens()
            self._plan_and_publish(tick, due_s)

    def _pattern_of(self, tick: ClockTick | None) -> PatternUpdate | None:
        """The pattern a cycle plans on: the newest, or in lockstep the newest published before the tick's time.
        The sequencer publishes a phase's pattern while it steps tick k, and a worker may hear it before or after
        it plans tick k: from tick k + 1 on every worker plans on it alike, else two runs of a mission differ.
        Holds the lock."""
        if tick is None or self.pattern is None or self.pattern.stamp_s < tick.t_s - 1e-9:
            return self.pattern
        return self.previous_pattern

    def _place_landing_discs(self) -> None:
        """The disc of each drone told to land: where the drone is at the first cycle after the request, which
        descends on it at once. The request comes while the sequencer steps tick k, before or after this worker
        heard the tick's states, and a lockstep worker plans tick k after the sequencer's ack: the disc is that of
        the state of t_k in every run. Holds the lock."""
        floor = self.mission.arena.floor + LOW_HOVER_M
        for d in sorted(self.to_land):
            group = self.info.group_of[d]
            hold = hold_update({group: {d: self.states[d].position}}, 0, self.states[d].stamp_s, height=floor)
            self.landing[d] = hold.groups[group]
        self.to_land.clear()

    def _plan_and_publish(self, tick: ClockTick | None, due_s: float | None) -> None:
        with self.lock:
            self._place_landing_discs()
            pattern = self._pattern_of(tick)
            groups = pattern.groups if pattern is not None else {}
            landing = dict(self.landing)
            drones = [d for d in self._active() if d in landing or self.info.group_of[d] in groups]
            if not drones:
                return
            now_s = max([tick.t_s if tick is not None else time.time()]
                        + ([self.states[d].stamp_s for d in drones] if tick is not None else []))
            # realtime: states and tracks are stamped on the sim's (motion capture's) clock, not on Unix time
            sensed_s = None if tick is not None else self.sensed.now()
            read, read_cpu = time.perf_counter(), time.thread_time()  # the planning thread's CPU: torch runs on it
            plans = plans_for_tick(self.plans, self.earlier_plans, None if tick is None else tick.tick, self.name)
            view = BusView(states=dict(self.states), plans=plans, tracks=dict(self.tracks),
                           swarm=frozenset(self._in_swarm(tick) | set(drones)),
                           pattern=pattern, landing=landing)
        problem = planning_problem(drones, view, self.info, now_s, self.predictor, sensed_s=sensed_s)
        self.planner.retune(self._cfg_of(pattern))
        plan = self.planner.plan(problem)
        # realtime: on the grid the cycles are due on, since each starts on the first motion-capture snapshot after
        # it is due, and that offset drifts with the sim's clock (a 0.3 % slower rate over a 20-cycle window)
        self.cycle_times.append(time.perf_counter() if due_s is None else due_s)
        times = self.cycle_times
        hz = (len(times) - 1) / (times[-1] - times[0]) if len(times) > 1 else 0.0
        tick_index = None if tick is None else tick.tick
        heights = self._heights(drones, view)
        planning_ms = planning_cpu_ms = None
        if tick is None:
            # the CPU interval nested in the wall one (read wall then CPU, and CPU then wall), and no longer than
            # it: of two clocks of their own resolution, the CPU one came out 0.3 us longer now and then
            cpu_end = time.thread_time()
            planning_ms = 1000.0 * (time.perf_counter() - read)
            planning_cpu_ms = min(planning_ms, 1000.0 * (cpu_end - read_cpu))
        commands = setpoints(problem, plan, self.predictor, cycle=self.cycle, tick=tick_index, now_s=now_s,
                             heights=heights, planning_ms=planning_ms, planning_cpu_ms=planning_cpu_ms)
        commanded = [(keys.setpoint(sp.drone), sp) for sp in commands]
        if not self.lockstep:  # the setpoints are the latency path (mocap frame -> drone): out before the plans
            self._put(commanded)
        shared = shared_plans(problem, plan, self.info, self.predictor, worker=self.name, cycle=self.cycle,
                              tick=tick_index, now_s=now_s, planner_hz=hz, heights=heights)
        self.cycle += 1
        with self.lock:
            self.plans.update((p.drone, p) for p in shared)
        plans = [(keys.plan(p.group, p.drone), p) for p in shared]
        if self.lockstep:
            # each plan just before its setpoint, as always: the setpoints complete the tick, the plans are then
            # already on their way to the neighbours, which read them at the next tick
            self._put([message for pair in zip(plans, commanded) for message in pair])
        else:
            self._put(plans)
        if len(times) > 1 and times[-1] - self.rate_reported >= RATE_REPORT_S:  # one cycle has no rate yet
            self.rate_reported = times[-1]
            self._put([(keys.worker_rate(self.name), WorkerRate(worker=self.name, cycle=self.cycle, planner_hz=hz,
                                                                drones=tuple(drones)))])

    def _cfg_of(self, pattern: PatternUpdate | None) -> PlannerConfig:
        """The planner settings of the pattern's phase: the mission's, with that phase's gains."""
        if pattern is None or not 0 <= pattern.phase_index < len(self.phase_cfgs):
            return self.cfg
        return self.phase_cfgs[pattern.phase_index]

    def _put(self, messages: list[tuple[str, Plan | Setpoint | WorkerRate]]) -> None:
        for key, payload in messages:
            self._publisher(key).put(payload.encode())

    def _warm_up(self) -> None:
        """Before the first phase (the takeoff leaves the time): plan the hosted drones once on its pattern, off
        the record (HostedPlanner.warm_up), and declare their publishers. Otherwise the first streamed cycle
        pays for both, 10-40 ms more than a cycle in a wall-clock run, on the latency path from the mocap frame
        to the drone."""
        with self.lock:
            if self.pattern is not None or tuple(self.hosted) == self.warmed:
                return
            self._refresh()
            if any(d not in self.states for d in self.hosted):
                return  # their states are not in yet
            self.warmed = tuple(self.hosted)
            first = full_size_update(self.mission, 0, time.time())
            drones = [d for d in self.hosted if self.info.group_of[d] in first.groups]
            view = BusView(states=dict(self.states), plans={}, tracks=dict(self.tracks),
                           swarm=frozenset(self.states), pattern=first)
        if drones:
            now_s = max(view.states[d].stamp_s for d in drones)
            self.planner.warm_up(planning_problem(drones, view, self.info, now_s, self.predictor))
        for d in self.warmed:
            self._publisher(keys.setpoint(d))
            self._publisher(keys.plan(self.info.group_of[d], d))
        self.log.info("planner warmed up for %s", ", ".join(drones) or "no drone of the first phase")

    def _heights(self, drones: list[str], view: BusView) -> dict[str, tuple[float, float]]:
        """Each drone's setpoint (z, vz): from where it is when it starts streaming, towards its group's height."""
        out = {}
        for d in drones:
            target = view.target(d, self.info.group_of[d]).height
            current = self.heights.get(d, float(view.states[d].position[2]))
            out[d] = next_height(current, self.info.flight_height if target is None else target, self.cfg.dt)
            self.heights[d] = out[d][0]
        return out

    def _states_ready(self, tick: ClockTick) -> bool:
        """Every active drone has a state of this tick (stamped at or after t_k), its group's obstacle tracks too
        once the tracker publishes them (it does once per tick, with the states), and the neighbours' plans this
        worker's stage plans on (groundstation.runtime.stages): a plan travels to this worker on another path
        than the tick, and planning before it came in would differ from run to run. And, while there is a
        sequencer, its ack of the tick: what it does in its step of tick k (a pattern, a land request, a revoke
        and the token it drops) is then in before the tick is planned. Holds the lock."""
        active = self._active()
        if not active:  # nothing to plan (and the plans it still holds may be of groups it no longer hears)
            return True
        groups = {self.info.group_of[d] for d in active}
        return (all(self.states[d].stamp_s >= tick.t_s - 1e-9 for d in active)
                and all(self.tracks[g].stamp_s >= tick.t_s - 1e-9 for g in groups if g in self.tracks)
                and not self._awaited(tick)
                and (self.sequencer_done >= tick.tick or not self.sequencer.alive))

    def _tokens_behind(self) -> bool:
        """The drones that stream differ from the tokens held (a phase started, a drone came or went)."""
        return set(self._active()) != set(self.tokens)

    def _awaited(self, tick: ClockTick) -> list[str]:
        """The drones whose plans the cycle of `tick` has yet to hear (stages.awaited): in the swarm, planned
        elsewhere and with their token up here (a drone whose worker died sends no more plans, whatever the ack
        says). Holds the lock."""
        planned_elsewhere = (self._in_swarm(tick) & self._in_swarm(None)) - set(self.hosted)
        return awaited(self.plans, planned_elsewhere, tick.tick, self.name)

    def _in_swarm(self, tick: ClockTick | None) -> set[str]:
        """The drones planned by a living worker (this one's included): in lockstep, as the sequencer's ack of the
        tick lists them, once it came; else those whose swarm/alive token is up. A token that drops reaches each
        worker at its own time, and one worker would plan tick k with a drone that another plans without. Holds
        the lock."""
        if tick is not None and tick.tick in self.members:
            return set(self.members[tick.tick])
        return {keys.drone_of_alive(k) for k in self.swarm.alive}

    def run_lockstep(self) -> None:
        while not self.rt.stopping:
            self._warm_up()
            ticks = self.ticks.take(timeout=0.02)
            if not ticks:
                with self.control:  # a phase started: the sequencer holds its tick until these tokens are up
                    self._sync_tokens()
                continue
            tick = ticks[-1]
            while True:
                with self.control:
                    self._sync_tokens()
                with self.state_arrived:
                    ready = self.state_arrived.wait_for(
                        lambda: self._states_ready(tick) or self.rt.stopping or self._tokens_behind(), STATE_WAIT_S)
                    if ready and not self._states_ready(tick) and not self.rt.stopping:
                        continue  # tokens to declare first: the sequencer holds a phase's first tick for them
                    if not ready:
                        self.log.warning("tick %d: after %.1f s no state of the tick for %s, no plan awaited from %s, "
                                         "sequencer %s; planning with the last ones", tick.tick, STATE_WAIT_S,
                                         ", ".join(d for d in self._active() if self.states[d].stamp_s < tick.t_s)
                                         or "-", ", ".join(self._awaited(tick)) or "-",
                                         "done" if self.sequencer_done >= tick.tick else "not done")
                break
            self.plan_cycle(tick)

    def run_realtime(self) -> None:
        # cycles are due at (k + phase) periods of Unix time: workers of one machine given different phases
        # (gs launch spreads them over the period) plan one after another instead of all on the same snapshot
        period = self.mission.clock.dt_s
        offset = self.options.phase * period

        def next_due() -> float:
            return math.ceil((time.time() - offset) / period) * period + offset

        def snapshots() -> int:
            return self.newest_states.arrivals(keys.STATES)

        next_t = next_due()
        while not self.rt.stopping:
            self._warm_up()
            self.rt.wait(max(0.0, next_t - time.time()))
            with self.state_arrived:  # the cycle is due: plan on the next motion-capture snapshot (at most a period)
                seen = snapshots()
                self.state_arrived.wait_for(lambda: snapshots() > seen or self.rt.stopping, period)
            self.plan_cycle(None, due_s=next_t)
            next_t += period
            if next_t < time.time() - period:  # fell behind by more than a cycle: skip, do not try to catch up
                next_t = next_due()


def fetch_mission(session: zenoh.Session, rt: ProcessRuntime) -> Mission:
    """The mission the sequencer serves on mission/file (waits for a sequencer up to MISSION_FETCH_S)."""
    deadline = time.monotonic() + MISSION_FETCH_S
    while not rt.stopping and time.monotonic() < deadline:
        for answer in call(session, keys.MISSION_FILE, None, MissionFile, timeout=1.0):
            if answer.reply is not None:
                return load_mission_text(answer.reply.text, source=answer.reply.path)
        rt.wait(0.5)
    raise InputError("no sequencer answered mission/file: give --mission or start the mission first",
                     where="--mission")


def run(options: WorkerOptions) -> int:
    """The worker process: returns its exit code (0 after a clean stop)."""
    mission = load_mission(options.mission) if options.mission is not None else None
    if mission is not None:
        unknown = [d for d in options.drones if d not in mission.drone_names]
        if unknown:
            raise InputError(f"not an enabled drone of mission {mission.name}: {', '.join(unknown)}", where="--drone")
    if options.capacity < len(options.drones):
        raise InputError(f"capacity {options.capacity} is less than the {len(options.drones)} drones given",
                         where="--workers-per-process")
    try:
        worker_id = keys.check_name(options.worker_id or default_worker_id(options.drones), "worker")
    except ValueError as exc:
        raise InputError(str(exc), where="--worker-id") from None
    torch.set_num_threads(1)  # many workers share the machine's cores; one thread each is the fastest overall
    lease = mission.workers.lease_ms if mission is not None else None
    bus = BusOptions(options.bus.connect, options.bus.listen, options.bus.zenoh_config, lease)
    with ProcessRuntime(worker_id, bus, log_level=options.log_level) as rt:
        if mission is None:
            mission = fetch_mission(rt.session, rt)
        worker = Worker(rt, mission, options, worker_id)
        worker.wire()
        (worker.run_lockstep if worker.lockstep else worker.run_realtime)()
    return 0
