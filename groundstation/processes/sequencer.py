"""`gs sequencer MISSION`: runs a mission over the bus (docs/runtime.md "The sequencer").

Stages: waiting (for workers, the radio and the tracker; every drone dispatched to a live worker)
-> takeoff (radio/cmd takeoff) -> phases in order (mission/pattern + mission/phase; coverage,
uniformity and pattern score from the drones' states against the current, elastically scaled
pattern; triggers; scheduled kills; liveliness: lost drones leave the swarm or are redispatched)
-> landing (revoke every drone, radio/cmd land) -> done (summary JSON, mission_completed event).

Clock: in lockstep the sequencer steps once per sim/clock tick, when the swarm's states of that tick
have arrived, and answers it on sequencer/ack; it holds the answer while a phase starts or a drone
is redispatched until the drones' swarm/alive tokens are up, so the sim does not advance while a
drone has no planner. In realtime it steps on a wall-clock timer at the planner rate.

Operator queries (gs/cmd/status, kill, land, emergency, advance) and mission/file are served here;
a crash kill asks `gs launch` (gs/launch/kill/<worker>) to SIGKILL the drone's worker.
"""

from __future__ import annotations

import hashlib
import json
import logging
import os
import queue
import signal
import socket
import threading
import time
from collections import deque
from collections.abc import Iterable
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Literal

import torch
import zenoh

from groundstation.bus import keys
from groundstation.bus.payloads import (COMMAND_WAIT_S, AdvanceCommand, AssignmentReply, AssignmentRequest, ClockTick,
                                        CommandReply, DronesCommand, DroneState, DroneStates, DroneStatus, Event,
                                        KillCommand, MissionFile, OperatorCommand, PatternUpdate, PhaseUpdate,
                                        RadioCommand, RadioStats, SimTruth, StatusReport, TickAck, WorkerAnnouncement,
                                        WorkerRate)
from groundstation.bus.qos import qos
from groundstation.bus.query import call, serve
from groundstation.bus.subscriber import LatestSubscriber, LivelinessWatcher, subscribe, subscribe_latest
from groundstation.errors import did_you_mean
from groundstation.mission import Mission, load_mission
from groundstation.processes.common import BusOptions, ProcessRuntime, resolve_lockstep
from groundstation.radio.flight_gate import land_duration_s
from groundstation.runtime.dispatch import Dispatch
from groundstation.runtime.formation import (LOW_HOVER_M, FormationFigures, group_figures, hold_update, path_end_s,
                                             pattern_update, warm_metrics)
from groundstation.runtime.slow_planners import SlowPlanners
from groundstation.runtime.summary import (PhaseRecord, RateAndLatency, TruthMonitor, geofence_holds, pattern_label,
                                           run_summary, tick_timeouts)
from groundstation.runtime.transitions import PhaseEnd, PhaseWatch
from groundstation.runtime.worker_core import CLIMB_SPEED_M_S

REQUIRED_PROCESSES = ("radio", "tracker")  # gs/alive/<name> tokens the sequencer waits for before takeoff
TAKEOFF_SETTLE_S = 0.5  # mission time after the takeoff trajectory before the first phase
LANDED_BELOW_M = 0.12  # a planned descent (to formation.LOW_HOVER_M) ends with the motors off once this low
DESCENT_SLACK_S = 3.0  # the descent may take this much longer than height / climb speed, then a high-level land
STATE_WAIT_S = 2.0  # lockstep: wall time a tick waits for the swarm's states of that tick
TOKEN_WAIT_S = 10.0  # lockstep: wall time a tick answer waits for swarm/alive tokens after a start or redispatch
CALL_TIMEOUT_S = 2.0
JOIN_QUIET_S = 2.0  # waiting stage: drones nobody claims are placed once no worker joined for this long (wall)
STATUS_PERIOD_S = 1.0


@dataclass(frozen=True)
class SequencerOptions:
    """`gs sequencer` settings."""

    mission: str
    bus: BusOptions
    summary: str | None = None
    lockstep: bool | None = None
    worker_wait_s: float = 60.0  # wall time to wait for workers before flying the drones that have one
    log_level: str = "info"


@dataclass
class _Command:
    """An operator query handed from zenoh's thread to the main loop, and its reply."""

    kind: str
    request: Any
    reply: CommandReply | None = None
    done: threading.Event = field(default_factory=threading.Event)
    state: str = "waiting"  # -> "running" (the main loop took it) or "cancelled" (the asker stopped waiting)
    lock: threading.Lock = field(default_factory=threading.Lock)

    def claim(self, state: str) -> bool:
        """Move from waiting to `state`; only the first of the main loop and the asker wins."""
        with self.lock:
            if self.state != "waiting":
                return False
            self.state = state
            return True


@dataclass
class _PendingTick:
    tick: ClockTick
    received: float  # wall time
    stepped_at: float | None = None
    not_before: float = 0.0  # wall time before which the answer is not sent (pacing while waiting)
    commands: int = 0  # radio/cmd tagged with this tick


class Sequencer:
    def __init__(self, rt: ProcessRuntime, mission: Mission, options: SequencerOptions, text: str) -> None:
        self.rt, self.mission, self.options, self.text = rt, mission, options, text
        self.session: zenoh.Session = rt.session
        self.log = logging.getLogger("gs.sequencer")
        self.lockstep = resolve_lockstep(options.lockstep, mission.clock.mode)
        self.lock = threading.Lock()
        self.events: queue.Queue[tuple[str, Any]] = queue.Queue()  # not SimpleQueue: processes/work_queue.py
        self.dispatch = Dispatch(mission.drone_names)
        self.states: dict[str, DroneState] = {}
        self.rates = RateAndLatency()
        self._rated: dict[str, int] = {}  # worker -> cycle of its last WorkerRate taken
        self.slow_planners = SlowPlanners(mission.clock.planner_hz)  # wall-clock mode only
        self.newest_rates: LatestSubscriber[WorkerRate] | None = None  # from wire(); a status can be asked for before
        self.truth = TruthMonitor({r.name: mission.robot_type(r).radius for r in mission.drones})
        self.tick_timeouts = tick_timeouts()
        self.geofence = geofence_holds()
        self.stage = "waiting"
        self.started_wall = time.time()
        self.first_clock_s: float | None = None
        self.now_s = 0.0
        self.t0: float | None = None  # mission time 0: when the first phase started (clock s)
        self.flying: list[str] = []
        self.killed: dict[str, str] = {}
        self.crash_kills: dict[str, list[str]] = {}  # worker -> drones killed by SIGKILL of it, until it is gone
        self.took_off: set[str] = set()  # the drones the takeoff lifted
        self.told_no_workers = False
        self.kills: list[dict[str, Any]] = []
        self.worker_deaths: list[dict[str, Any]] = []
        self.redispatches: list[dict[str, Any]] = []
        self.done_events: set[int] = set()
        self.phase_index: int | None = None
        self.pattern: PatternUpdate | None = None
        self.watch: PhaseWatch | None = None
        self.figures: FormationFigures | None = None
        self.records: list[PhaseRecord] = []
        self.completed = False
        self.advance_requested = False
        self.await_tokens: set[str] = set()
        self.descending: dict[str, tuple[str, float]] = {}  # drone -> (its worker, deadline s): a planned descent
        self.pending: _PendingTick | None = None
        self.takeoff_end = self.land_end = self.settle_until = self.settle_from = 0.0
        self.wait_started = self.last_join = time.monotonic()
        self.last_status = 0.0
        self.status = self._status_report()

    # -- bus wiring -------------------------------------------------------------------------------
    def wire(self) -> None:
        s = self.session
        self.publishers = {key: s.declare_publisher(key, **qos(key, lockstep=self.lockstep).kwargs()) for key in (
            keys.MISSION_PATTERN, keys.MISSION_PHASE, keys.RADIO_CMD, keys.EVENTS, keys.STATUS, keys.SEQUENCER_ACK)}
        # the tracker's snapshots come at the mocap rate; the sequencer reads the newest when it steps
        states, self.newest_states = subscribe_latest(s, keys.STATES, DroneStates, logger=self.log)
        # the workers' rates, not their plans (150 a second in aero.yaml, each a wake-up of this process)
        rates, self.newest_rates = subscribe_latest(s, keys.ALL_WORKER_RATES, WorkerRate, logger=self.log)
        self.subs = [
            states,
            rates,
            subscribe(s, keys.SIM_TRUTH, SimTruth, self._on_truth, logger=self.log),
            subscribe(s, keys.EVENTS, Event, self._on_event, logger=self.log),
            subscribe(s, keys.RADIO_STATS, RadioStats, lambda _k, r: self.rates.add_radio(r), logger=self.log),
        ]
        if self.lockstep:
            self.subs.append(subscribe(s, keys.SIM_CLOCK, ClockTick, lambda _k, t: self.events.put(("tick", t)),
                                       logger=self.log))
        self.alive = LivelinessWatcher(s, keys.ALL_ALIVE, logger=self.log)
        self.processes = LivelinessWatcher(s, keys.ALL_PROCESSES, logger=self.log)
        self.workers = LivelinessWatcher(s, keys.ALL_WORKERS, lambda key, up: self.events.put(
            ("worker_up" if up else "worker_down", keys.worker_of(key))), logger=self.log)
        self.queryables = [
            serve(s, keys.CMD_STATUS, None, lambda _k, _r: self.status, logger=self.log),
            serve(s, keys.MISSION_FILE, None, lambda _k, _r: self._mission_file(), logger=self.log),
            serve(s, keys.CMD_KILL, KillCommand, lambda _k, r: self._ask("kill", r), logger=self.log),
            serve(s, keys.CMD_LAND, DronesCommand, lambda _k, r: self._ask("land", r), logger=self.log),
            serve(s, keys.CMD_EMERGENCY, DronesCommand, lambda _k, r: self._ask("emergency", r), logger=self.log),
            serve(s, keys.CMD_ADVANCE, AdvanceCommand, lambda _k, r: self._ask("advance", r), logger=self.log),
        ]
        self.rt.announce()
        self.rt.on_exit(self._unwire)

    def _unwire(self) -> None:
        """Undeclare everything before the session closes: zenoh objects left to the garbage collector at
        interpreter exit can hang it."""
        for entity in (*self.queryables, *self.subs, self.alive, self.processes, self.workers,
                       *self.publishers.values()):
            entity.undeclare()

    def _refresh_states(self) -> None:
        snapshot = self.newest_states.latest().get(keys.STATES)
        if snapshot is not None:
            with self.lock:
                self.states.update((state.drone, state) for state in snapshot.states)

    def _on_truth(self, _key: str, truth: SimTruth) -> None:
        with self.lock:
            self.truth.add(truth)

    def _on_event(self, _key: str, event: Event) -> None:
        if event.kind == "crash" and event.source == "sim":
            with self.lock:
                self.truth.add_crash(event)
            for drone in (event.drone, event.data.get("other")):
                if drone in self.mission.robots:
                    self.events.put(("crashed", drone))
        elif event.kind == "tick_timeout" and event.source in ("sim", "radio"):
            with self.lock:
                self.tick_timeouts.add(event)
        elif event.kind == "geofence" and event.source == "radio":
            with self.lock:
                self.geofence.add(event)
        elif event.kind == "land" and event.source == "radio" and event.drone in self.mission.robots:
            self.events.put(("radio_landed", event.drone))  # its setpoints stopped (land_after_silence_s)

    def _mission_file(self) -> MissionFile:
        return MissionFile(name=self.mission.name, path=self.options.mission, text=self.text,
                           sha256=hashlib.sha256(self.text.encode()).hexdigest())

    def _ask(self, kind: str, request: OperatorCommand) -> CommandReply:
        """Hand an operator query to the main loop and wait for its reply, as long as its asker waits."""
        command = _Command(kind, request)
        self.events.put(("command", command))
        # a command whose asker gives up must not run later (a land queued before the first lockstep tick went
        # out, for every drone, once the tick came; a kill taken after `gs kill` said it failed): it is cancelled
        # when the asker stops waiting; one the main loop has begun is waited for
        if not command.done.wait(request.wait_s) and command.claim("cancelled"):
            return CommandReply(ok=False, message=f"the sequencer did not take {kind} within {request.wait_s:.1f} s; "
                                                  "it will not be carried out")
        command.done.wait(COMMAND_WAIT_S)
        if command.reply is None:
            return CommandReply(ok=False, message=f"the sequencer began {kind} but did not finish it within "
                                                  f"{request.wait_s + COMMAND_WAIT_S:g} s")
        return command.reply

    # -- publishing -------------------------------------------------------------------------------
    def _put(self, key: str, payload: Any) -> None:
        self.publishers[key].put(payload.encode())

    def _event(self, kind: str, message: str, drone: str | None = None, **data: Any) -> None:
        self.log.info("%s%s: %s", kind, f" {drone}" if drone else "", message)
        self._put(keys.EVENTS, Event(kind=kind, stamp_s=self.now_s, source="sequencer", message=message, drone=drone,
                                     data=data))

    def _radio(self, action: str, drones: list[str], **fields: Any) -> None:
        """radio/cmd; in lockstep tagged with the open tick, whose answer then counts it (TickAck.commands)."""
        tick = self.pending.tick.tick if self.lockstep and self.pending is not None else None
        if tick is not None:
            self.pending.commands += 1
        self._put(keys.RADIO_CMD, RadioCommand(action=action, drones=tuple(drones), stamp_s=self.now_s, tick=tick,
                                               **fields))

    def _radio_land(self, drones: list[str]) -> None:
        """A high-level land to the floor for `drones` (none named: every drone)."""
        self._radio("land", drones, height=self.mission.arena.floor, duration_s=self._land_duration())

    def _record_kill(self, drone: str, mode: str, source: str, worker: str | None) -> None:
        """The drone is out for good (its state: killed), and the summary's kills say how."""
        self.killed[drone] = mode
        self.kills.append({"drone": drone, "at_s": self._mission_time(), "mode": mode, "source": source,
                           "worker": worker})

    def _mission_time(self) -> float:
        return 0.0 if self.t0 is None else self.now_s - self.t0

    # -- workers ----------------------------------------------------------------------------------
    def _assign(self, worker: str, action: str, drones: list[str]) -> AssignmentReply | None:
        request = AssignmentRequest(action=action, drones=tuple(drones),
                                    groups={d: self.mission.robots[d].group for d in drones},
                                    epoch=self.dispatch.next_epoch(), mission=self.mission.name)
        for answer in call(self.session, keys.assignment(worker), request, AssignmentReply, timeout=CALL_TIMEOUT_S):
            if answer.reply is not None:
                if not answer.reply.ok:
                    self.log.warning("%s of %s refused by %s: %s", action, drones, worker, answer.reply.message)
                return answer.reply
            self.log.warning("%s of %s on %s failed: %s", action, drones, worker, answer.error)
        return None

    def _worker_up(self, worker: str) -> None:
        answers = call(self.session, keys.worker(worker), None, WorkerAnnouncement, timeout=CALL_TIMEOUT_S)
        announcement = next((a.reply for a in answers if a.reply is not None), None)
        if announcement is None:
            self.log.warning("worker %s holds its token but did not announce itself", worker)
            return
        # a worker that served an earlier sequencer of this mission (one restarted on the same bus) counts that
        # one's assignments: go on from its epoch, or it refuses each of ours as stale
        counted = self._assign(worker, "query", [])
        if counted is not None:
            self.dispatch.epoch = max(self.dispatch.epoch, counted.epoch)
        refused = self.dispatch.join(announcement)
        if refused:
            self._assign(worker, "revoke", refused)
        self._event("worker_joined", f"worker {worker} ({announcement.device}, capacity {announcement.capacity}) "
                                     f"on {announcement.host} pid {announcement.pid}",
                    worker=worker, drones=list(self.dispatch.workers[worker].drones))
        self.last_join = time.monotonic()

    def _place(self, drones: list[str]) -> list[str]:
        """Dispatch `drones` to live workers; returns those now placed."""
        placed = []
        for worker, batch in self.dispatch.plan(drones):
            reply = self._assign(worker, "dispatch", list(batch))
            if reply is not None and reply.ok:
                self.dispatch.assign(worker, batch)
                placed.extend(batch)
        if placed and self.pattern is not None:
            self._put(keys.MISSION_PATTERN, self.pattern)  # a worker that joined late has not seen it yet
        return placed

    def _worker_down(self, worker: str) -> None:
        orphans = self.dispatch.lose(worker)
        crashed = self.crash_kills.pop(worker, [])  # killed with it, already out of the swarm
        planned = [d for d in self.mission.drone_names if d in crashed or d in orphans]
        self.worker_deaths.append({"worker": worker, "at_s": self._mission_time(), "drones": planned})
        killed = f"; {', '.join(crashed)} killed by crash" if crashed else ""
        self._event("worker_lost", f"worker {worker} is gone (planned {', '.join(planned) or 'nothing'}{killed})",
                    worker=worker, drones=planned)
        for drone in orphans:
            if drone not in self.flying:
                continue
            if self.mission.workers.on_death == "redispatch":
                placed = self._place([drone])
                if placed:
                    to = self.dispatch.owner[drone]
                    self.redispatches.append({"drone": drone, "from": worker, "to": to, "at_s": self._mission_time()})
                    self._event("redispatch", f"{drone}: planned by {to} now (was {worker})", drone, worker=to)
                    self.await_tokens.add(drone)
                    continue
                self.log.warning("no live worker can take %s over: it lands", drone)
            self._leave_swarm(drone, reason="its worker died")

    def _leave_swarm(self, drone: str, reason: str, *, land: bool = True) -> None:
        """The drone leaves the swarm for good and the pattern rescales. land: its worker, if alive, lowers it
        by a planned descent (still avoiding the others; see _finish_descents), else a high-level land;
        land False (a crash, an emergency stop): it is only revoked."""
        worker = self.dispatch.retire(drone)
        alive = worker is not None and worker in self.dispatch.workers
        if drone in self.flying:
            self.flying.remove(drone)
        if land and alive and (reply := self._assign(worker, "land", [drone])) is not None and reply.ok:
            self.descending[drone] = (worker, self.now_s + self._descent_s())
        else:
            if alive:
                self._assign(worker, "revoke", [drone])
            if land:
                self._radio_land([drone])
        self._event("drone_lost", f"{drone} left the swarm ({reason})", drone)
        self._rescale()

    def _finish_descents(self, *, everyone: bool = False) -> None:
        """Drones that left the swarm and descend under their worker: once low, revoke them and stop their
        motors; after the descent's time (or everyone: the mission lands), a high-level land."""
        floor = self.mission.arena.floor
        for drone, (worker, deadline) in list(self.descending.items()):
            with self.lock:
                low = drone in self.states and self.states[drone].position[2] < floor + LANDED_BELOW_M
            if not (low or everyone or self.now_s >= deadline):
                continue
            del self.descending[drone]
            if worker in self.dispatch.workers:
                self._assign(worker, "revoke", [drone])
            if low:
                self._radio("stop", [drone])
            else:
                self._radio_land([drone])

    def _descent_s(self) -> float:
        """How long a planned descent from the flight height may take (then a high-level land), s."""
        return (self.mission.takeoff.height - self.mission.arena.floor) / CLIMB_SPEED_M_S + DESCENT_SLACK_S

    def _rescale(self) -> None:
        """Publish the current phase's pattern sized for the drones in the swarm now (s = sqrt(N / N_ref))."""
        if self.stage == "settling":
            self.pattern = self._hold_pattern()
        elif self.stage == "phase" and self.pattern is not None:
            start = next(iter(self.pattern.groups.values())).start_s
            self.pattern = pattern_update(self.mission, self.phase_index, self._agents(), start, self.now_s)
        else:
            return
        self._put(keys.MISSION_PATTERN, self.pattern)

    def _agents(self) -> dict[str, int]:
        return {g: sum(1 for d in self.flying if self.mission.robots[d].group == g) for g in self.mission.group_names}

    def _land_duration(self) -> float:
        return land_duration_s(self.mission.takeoff.height - self.mission.arena.floor)

    # -- kills and operator commands --------------------------------------------------------------
    def _kill(self, drone: str, mode: str, source: str) -> tuple[bool, str]:
        if self.stage not in ("takeoff", "phase"):
            return False, f"{drone} is not flying in the swarm (stage {self.stage})"
        if drone not in self.flying:
            return False, f"{drone} is not flying in the swarm"
        worker = self.dispatch.owner.get(drone)
        if mode == "crash":
            if worker in self.crash_kills:  # SIGKILLed for another of its drones, not yet seen gone
                ok, message = True, f"worker {worker} killed already"
            else:
                ok, message = self._crash_worker(worker)
            if not ok:
                return False, message
            self.crash_kills.setdefault(worker, []).append(drone)  # type: ignore[arg-type]  # worker set: _crash_worker
            self.dispatch.retire(drone)
            self.flying.remove(drone)
            if self.stage == "takeoff":
                # the firmware's watchdog guards streamed setpoints; in the high-level takeoff nothing has
                # streamed yet, and the drone would hover where the takeoff left it
                self._radio_land([drone])
            self._rescale()
        else:
            self._leave_swarm(drone, reason=f"killed by {source}")
            message = f"{drone} lands"
        self._record_kill(drone, mode, source, worker)
        self._event("kill", f"{drone} killed ({mode}, {source})", drone, mode=mode)
        return True, message

    def _crash_worker(self, worker: str | None) -> tuple[bool, str]:
        """SIGKILL the worker process: through gs launch (it knows the kill is intended), else by pid on this host."""
        if worker is None:
            return False, "no worker plans it"
        for answer in call(self.session, keys.launch_kill(worker), None, CommandReply, timeout=CALL_TIMEOUT_S):
            if answer.reply is not None:
                return answer.reply.ok, answer.reply.message
        record = self.dispatch.workers.get(worker)
        if record is not None and record.host == socket.gethostname() and record.pid > 0:
            try:
                os.kill(record.pid, signal.SIGKILL)
            except OSError as exc:
                return False, f"cannot SIGKILL worker {worker} (pid {record.pid}): {exc.strerror}"
            return True, f"worker {worker} (pid {record.pid}) killed"
        return False, f"worker {worker} runs elsewhere and no gs launch can kill it"

    def _command(self, command: _Command) -> CommandReply:
        kind, request = command.kind, command.request
        if kind == "advance":
            if self.stage != "phase":
                return CommandReply(ok=False, message=f"no phase is running (stage {self.stage})")
            phase = self.mission.phases[self.phase_index]
            if phase.trigger.type != "operator":
                return CommandReply(ok=False, message=f"phase {phase.name} ends on {phase.trigger.type}, not operator: "
                                                      "gs advance ends only phases whose trigger is operator")
            self.advance_requested = True
            return CommandReply(ok=True, message=f"phase {phase.name} will end")
        names = list(dict.fromkeys(request.drones))  # each once, in the order given
        if kind == "kill" and not names:
            return CommandReply(ok=False, message="name the drones to kill")
        unknown = [d for d in names if d not in self.mission.drone_names]
        if unknown:
            shown = ", ".join(d + did_you_mean(d, self.mission.drone_names) for d in unknown)
            return CommandReply(ok=False, message=f"not {'a drone' if len(unknown) == 1 else 'drones'} of mission "
                                                  f"{self.mission.name}: {shown}")
        if kind == "kill":
            results = [(d, *self._kill(d, request.mode, "operator")) for d in names]
            return CommandReply(ok=any(ok for _, ok, _ in results), message="; ".join(m for _, _, m in results),
                                drones=tuple(d for d, ok, _ in results if ok))
        # before the takeoff nothing flies: naming some drones is not naming them all
        everyone = not names or (bool(self.flying) and set(names) >= set(self.flying))
        if kind == "emergency":
            self._radio("emergency", names)
            self._event("emergency", f"emergency stop of {', '.join(names) or 'every drone'}")
            for d in names:
                worker = self.dispatch.owner.get(d)
                if d in self.flying and not everyone:
                    self._leave_swarm(d, reason="emergency stop", land=False)
                if d not in self.killed:  # before the takeoff: it must not be told to fly
                    self._record_kill(d, "emergency", "operator", worker)
            if everyone:
                if self.stage == "phase":
                    self._record_phase("aborted", converged=False)
                self.completed = False  # also in the final landing: the drones fell, they did not land
                self._land_all(completed=False, radio=False)
            cut = tuple(names or self.mission.drone_names)
            return CommandReply(ok=True, message=f"motors cut: {', '.join(cut)}", drones=cut)
        if self.stage in ("settling", "landing", "done"):
            return CommandReply(ok=True, message=f"every drone is landing already (stage {self.stage})")
        if everyone:
            self._end_early()
            return CommandReply(ok=True, message="every drone holds, then lands; the mission ends",
                                drones=tuple(self.flying))
        landing = [d for d in names if d in self.flying]
        for d in landing:
            self._leave_swarm(d, reason="operator land")
        return CommandReply(ok=bool(landing), message=f"landing {', '.join(landing) or 'nothing (not flying)'}",
                            drones=tuple(landing))

    # -- the mission ------------------------------------------------------------------------------
    def _ready_to_fly(self) -> bool:
        if self.dispatch.unplaced() and time.monotonic() - self.last_join >= JOIN_QUIET_S:
            # workers started with --drone claim their drones when they announce: place the others only once
            # announcements have stopped coming, so that a spare worker does not take a claimed drone
            self._place(self.dispatch.unplaced())
        unplaced = self.dispatch.unplaced()
        placed = [d for d in self.mission.drone_names if d in self.dispatch.owner]
        waited = time.monotonic() - self.wait_started
        processes = {keys.process_of(k) for k in self.processes.alive}
        if not placed and waited >= self.options.worker_wait_s and not self.told_no_workers:
            self.told_no_workers = True  # it goes on waiting: a worker may still join (gs worker --connect)
            self._event("workers_missing", f"no worker has joined after {waited:.0f} s: the swarm waits for one "
                                           "(gs worker --connect)", drones=unplaced)
        if not set(REQUIRED_PROCESSES) <= processes or not placed:
            return False
        if unplaced and waited < self.options.worker_wait_s:
            return False
        with self.lock:
            return all(d in self.states for d in placed)

    def step(self, now_s: float) -> None:
        """Advance the mission to clock time now_s (sim time in lockstep, Unix time in realtime)."""
        self.now_s = now_s
        self._refresh_states()
        if self.first_clock_s is None:
            self.first_clock_s = now_s
        self._finish_descents()
        if self.stage == "phase":
            self._run_events()
        if self.stage in ("takeoff", "phase") and not self.flying:
            self._end_early()  # the last drone left the swarm (killed, its worker died, it crashed)
        if self.stage == "waiting" and self._ready_to_fly():
            self._take_off()
        elif self.stage == "takeoff" and now_s >= self.takeoff_end:
            self._start_phase(0)
        elif self.stage == "phase":
            self._measure()
            end = self.watch.update(now_s, None if self.figures is None else self.figures.coverage,
                                    operator=self.advance_requested)
            self.advance_requested = False
            if end is not None:
                self._end_phase(end)
        # drones that left the swarm just before finish their planned descents first: a high-level land would
        # take them straight down, onto whoever stands below
        elif self.stage == "settling" and ((self._all_low(self.flying) and not self.descending)
                                           or now_s >= self.settle_until):
            low = self._all_low(self.flying)
            if not low:
                self.log.warning("the planned descent took over %.1f s: high-level land", now_s - self.settle_from)
            self._land_all(completed=self.completed, action="stop" if low else "land")
        elif self.stage == "landing" and now_s >= self.land_end and (
                # also the drones that left the swarm: a crash kill's comes down under its firmware's watchdog
                self._all_low(self.took_off) or now_s >= self.land_end + self._land_duration()):
            self._finish()
        self.status = self._status_report()

    def _take_off(self) -> None:
        self.flying = [d for d in self.mission.drone_names if d in self.dispatch.owner and d not in self.killed]
        self.took_off = set(self.flying)
        left = [d for d in self.mission.drone_names if d not in self.dispatch.owner]
        if left:
            waited = time.monotonic() - self.wait_started
            self._event("workers_missing", f"no worker for {', '.join(left)} after {waited:.0f} s: they stay on the "
                                           "ground", drones=left)
        for d in self.mission.drone_names:
            if d not in self.flying:
                self.dispatch.retire(d)
        if not self.flying:  # an empty takeoff would go out as one for every drone (radio/cmd: none named = all)
            self.log.error("no drone can fly (none has a worker, or every one was cut): the mission ends")
            self.completed = False
            self._finish()
            return
        t = self.mission.takeoff
        self._radio("takeoff", self.flying, height=t.height, duration_s=t.duration_s)
        self.log.info("takeoff of %s to %.2f m", ", ".join(self.flying), t.height)
        self.takeoff_end = self.now_s + t.duration_s + TAKEOFF_SETTLE_S
        self.stage = "takeoff"

    def _start_phase(self, index: int) -> None:
        if self.t0 is None:
            self.t0 = self.now_s
        phase = self.mission.phases[index]
        self.stage, self.phase_index = "phase", index
        self.pattern = pattern_update(self.mission, index, self._agents(), self.now_s, self.now_s)
        ends = [e for e in (path_end_s(g) for g in self.pattern.groups.values()) if e is not None]
        self.watch = PhaseWatch(phase, started_s=self.now_s, path_end_s=max(ends) if ends else None)
        self.figures = None
        self._put(keys.MISSION_PATTERN, self.pattern)
        self._put(keys.MISSION_PHASE, PhaseUpdate(index=index, name=phase.name, phases=len(self.mission.phases),
                                                  started_s=self.now_s, trigger=phase.trigger.type))
        self._event("phase_started", f"phase {phase.name} ({phase.trigger.type})", index=index)
        self.await_tokens |= set(self.flying)

    def _run_events(self) -> None:
        for i, event in enumerate(self.mission.events):
            if i not in self.done_events and self._mission_time() >= event.at_s - 1e-9:
                self.done_events.add(i)
                for drone in event.kill:
                    ok, message = self._kill(drone, event.mode, "event")
                    if not ok:
                        self.log.warning("event %d: %s", i, message)

    def _measure(self) -> None:
        """The phase's figures now: per group against its region; the phase takes the worst group."""
        with self.lock:
            states = dict(self.states)
        per_group = []
        for group, pattern in self.pattern.groups.items():
            members = [d for d in self.flying if self.mission.robots[d].group == group and d in states]
            if members:
                per_group.append(group_figures([states[d].position for d in members], pattern, self.now_s))
        if not per_group:
            self.figures = None
            return
        unif = [f.uniformity for f in per_group if f.uniformity is not None]
        self.figures = FormationFigures(coverage=min(f.coverage for f in per_group),
                                        uniformity=min(unif) if unif else None,
                                        pattern_score=min(f.pattern_score for f in per_group),
                                        agents=sum(f.agents for f in per_group))

    def _record_phase(self, ended_by: str, converged: bool) -> None:
        phase = self.mission.phases[self.phase_index]
        f = self.figures
        self.records.append(PhaseRecord(
            name=phase.name, pattern=pattern_label(phase.pattern), start_s=self.watch.started_s - self.t0,
            end_s=self.now_s - self.t0, converged=converged, coverage=None if f is None else f.coverage,
            uniformity=None if f is None else f.uniformity, pattern_score=None if f is None else f.pattern_score,
            agents_alive=len(self.flying), ended_by=ended_by))
        self._event("phase_ended", f"phase {phase.name} ended ({ended_by}), coverage "
                                   f"{'-' if f is None else f'{f.coverage:.3f}'}", index=self.phase_index,
                    coverage=None if f is None else f.coverage, converged=converged, ended_by=ended_by)

    def _end_phase(self, end: PhaseEnd) -> None:
        self._record_phase(end.reason, end.converged)
        if self.phase_index + 1 < len(self.mission.phases):
            self._start_phase(self.phase_index + 1)
        else:
            self._hold(completed=all(r.ended_by != "cap" for r in self.records))

    def _end_early(self) -> None:
        """The operator lands everyone, or the last drone left: the running phase is recorded as aborted, the
        swarm holds, then lands (before the first phase: a high-level land)."""
        if self.stage == "phase":
            self._record_phase("aborted", converged=False)
            self._hold(completed=False)
        else:
            self._land_all(completed=False)

    def _hold_pattern(self) -> PatternUpdate:
        with self.lock:
            positions = {g: {d: self.states[d].position for d in self.flying
                             if self.mission.robots[d].group == g and d in self.states}
                         for g in self.mission.group_names}
        return hold_update(positions, self.phase_index or 0, self.now_s, height=self.mission.arena.floor + LOW_HOVER_M)

    def _hold(self, *, completed: bool) -> None:
        """Land by a planned descent (settling stage): the swarm holds where it is (formation.hold_update)
        and descends with its planners still keeping the drones apart; the motors stop once all are low."""
        self.completed = completed
        self.pattern = self._hold_pattern()
        self._put(keys.MISSION_PATTERN, self.pattern)
        self.stage, self.settle_from = "settling", self.now_s
        self.settle_until = self.now_s + self._descent_s()
        self.log.info("descending (%s)", "mission completed" if completed else "mission ended early")

    def _all_low(self, drones: Iterable[str]) -> bool:
        """Every one of `drones` is below floor + LANDED_BELOW_M (from its state)."""
        limit = self.mission.arena.floor + LANDED_BELOW_M
        with self.lock:
            return all(self.states[d].position[2] < limit for d in drones if d in self.states)

    def _land_all(self, *, completed: bool, radio: bool = True, action: str = "land") -> None:
        """Revoke every drone from its worker; land them all (action "stop": motors off, for drones that
        already descended; radio False: nothing, after an emergency stop)."""
        if self.stage in ("landing", "done"):
            return
        self.completed = completed
        self._finish_descents(everyone=True)
        for worker, record in list(self.dispatch.workers.items()):
            if record.drones:
                self._assign(worker, "revoke", list(record.drones))
                for d in list(record.drones):
                    self.dispatch.release(d)
        if radio and action == "stop":
            if self.flying:  # only those that descended: one that left the swarm may still be on its way down
                self._radio("stop", list(self.flying))
        elif radio:
            self._radio_land([])
        self.log.info("landing every drone (%s)", "mission completed" if completed else "mission aborted")
        self.stage = "landing"
        self.land_end = self.now_s + self._land_duration() + 1.0
        self.await_tokens.clear()

    def _finish(self) -> None:
        self.stage = "done"
        summary = self.summary()
        if self.options.summary:
            path = Path(self.options.summary)
            path.parent.mkdir(parents=True, exist_ok=True)
            path.write_text(json.dumps(summary, indent=2) + "\n", encoding="utf-8")
            self.log.info("summary written to %s", path)
        self._event("mission_completed", f"mission {self.mission.name} "
                                         f"{'completed' if self.completed else 'ended without completing'}",
                    completed=self.completed, summary=self.options.summary)

    def _take_rates(self) -> None:
        """The planner rate of every drone in a WorkerRate that arrived since the last call (the newest per worker)."""
        for rate in (self.newest_rates.latest() if self.newest_rates is not None else {}).values():
            if self._rated.get(rate.worker) != rate.cycle:
                self._rated[rate.worker] = rate.cycle
                for drone in rate.drones:
                    self.rates.add_rate(drone, rate.planner_hz)
                if not self.lockstep:
                    self._follow_rate(rate)

    def _follow_rate(self, rate: WorkerRate) -> None:
        """Wall-clock mode: tell the operator when a worker plans under the mission's rate (runtime.slow_planners)."""
        change = self.slow_planners.update(rate.worker, rate.planner_hz, rate.cycle)
        target = self.slow_planners.target_hz
        if change == "slow":
            self._event("planner_slow", f"worker {rate.worker} plans at {rate.planner_hz:.1f} Hz, under the mission's "
                                        f"{target:g} Hz: this machine is not keeping up and the drones may come closer "
                                        f"than planned", worker=rate.worker, planner_hz=rate.planner_hz,
                        drones=list(rate.drones))
        elif change == "recovered":
            self.log.info("worker %s plans at %.1f Hz again", rate.worker, rate.planner_hz)

    def summary(self) -> dict[str, Any]:
        self._take_rates()
        with self.lock:
            truth = self.truth
            sim_time = 0.0 if self.first_clock_s is None else self.now_s - self.first_clock_s
            return run_summary(mission=self.mission.name, completed=self.completed, phases=self.records,
                               drones=len(self.mission.drone_names), truth=truth, kills=self.kills,
                               wall_time_s=time.time() - self.started_wall, sim_time_s=sim_time,
                               clock=self.clock_mode, rates=self.rates, tick_timeouts=self.tick_timeouts,
                               geofence=self.geofence, worker_deaths=self.worker_deaths,
                               redispatches=self.redispatches)

    @property
    def clock_mode(self) -> Literal["lockstep", "realtime"]:
        """The run's clock, as the summary and the status name it."""
        return "lockstep" if self.lockstep else "realtime"

    # -- status -----------------------------------------------------------------------------------
    def _drone_state(self, drone: str) -> str:
        if drone in self.truth.collided:
            return "crashed"
        if drone in self.killed:
            return "killed"
        if drone in self.flying and self.stage not in ("landing", "done"):
            return "taking_off" if self.stage == "takeoff" else "flying"
        if drone in self.took_off:  # it left the swarm or the swarm lands: on its way down until it is low
            return "landed" if self._all_low([drone]) else "landing"
        return "grounded"

    def _status_report(self) -> StatusReport:
        self._take_rates()
        with self.lock:
            states = dict(self.states)
        alive = self._tokens_seen() if hasattr(self, "alive") else set()
        drones = []
        for d in self.mission.drone_names:
            st = states.get(d)
            position = st.position if st is not None else self.mission.robots[d].initial_position
            drones.append(DroneStatus(
                name=d, state=self._drone_state(d) if st is None or not st.lost else "tracking_lost",
                position=position, alive=d in alive, planner_hz=self.rates.planner_hz.get(d) if d in alive else None,
                latency_ms=self.rates.latency_ms(d) if d in alive else None, worker=self.dispatch.owner.get(d),
                ack_rate=self.rates.ack_rate.get(d), link_errors=self.rates.link_errors.get(d, (0, None))[0]))
        phase = self.mission.phases[self.phase_index].name if self.phase_index is not None else None
        f = self.figures
        # outside a phase, "phase" names the stage (waiting, takeoff, settling, landing, done)
        return StatusReport(mission=self.mission.name, phase=phase if self.stage == "phase" else self.stage,
                            phase_index=self.phase_index, stamp_s=self.now_s,
                            coverage=None if f is None else f.coverage,
                            uniformity=None if f is None else f.uniformity,
                            pattern_score=None if f is None else f.pattern_score, drones=tuple(drones),
                            latency_stages=self.rates.run_stages, clock=self.clock_mode,
                            tick_timeouts=self.tick_timeouts.count, geofence_holds=self.geofence.count)

    # -- the main loop ----------------------------------------------------------------------------
    def _members(self) -> tuple[str, ...]:
        """The drones in the swarm after this step, in mission order, for the workers (sequencer/ack): planned by
        a living worker, flying or descending, with the swarm/alive token this sequencer has seen. A drone it
        revoked in the step is out at once, wherever its dropped token has reached."""
        alive = self._tokens_seen()
        planned = set(self.dispatch.owner) | set(self.descending)
        return tuple(d for d in self.mission.drone_names if d in planned and d in alive)

    def _tokens_seen(self) -> set[str]:
        """The drones whose swarm/alive token this sequencer sees up."""
        return {keys.drone_of_alive(k) for k in self.alive.alive}

    def _tokens_up(self) -> bool:
        alive = self._tokens_seen()
        return all(d in alive for d in self.await_tokens if d in self.flying)

    def _states_of(self, tick: ClockTick) -> bool:
        self._refresh_states()
        with self.lock:
            return all(self.states[d].stamp_s >= tick.t_s - 1e-9 for d in self.flying if d in self.states)

    def _service_tick(self) -> None:
        pending = self.pending
        if pending is None:
            return
        wall = time.monotonic()
        if pending.stepped_at is None:
            if not self._states_of(pending.tick) and wall - pending.received < STATE_WAIT_S:
                return
            self.step(pending.tick.t_s)
            pending.stepped_at = wall
            if self.stage == "waiting":  # nothing flies yet: go no faster than real time
                pending.not_before = pending.received + pending.tick.dt_s
        if self.stage == "waiting" and pending.tick.t_s == self.first_clock_s \
                and wall - pending.stepped_at < self._takeoff_hold_s():
            # hold the clock on the first tick until the takeoff can go: on which tick the drones take off must
            # not depend on how fast the workers came up, or two runs of a mission differ from there on
            self.step(pending.tick.t_s)
            if self.stage == "waiting":
                return
        if wall < pending.not_before:
            return
        if self.await_tokens and not self._tokens_up():
            if wall - pending.stepped_at < TOKEN_WAIT_S:
                return
            self.log.warning("tick %d: no swarm/alive token for %s after %.0f s; going on", pending.tick.tick,
                             ", ".join(sorted(self.await_tokens)), TOKEN_WAIT_S)
        self.await_tokens.clear()
        self._put(keys.SEQUENCER_ACK, TickAck(tick=pending.tick.tick, source="sequencer", drones=self._members(),
                                              commands=pending.commands))
        self.pending = None

    def _takeoff_hold_s(self) -> float:
        """Wall time a lockstep tick is held for the takeoff: the worker wait, within the mission's start timeout
        (the sim and the radio manager wait that much longer for tick 0, so the sequencer's ack always comes
        first); then the clock runs on at real time."""
        return min(self.options.worker_wait_s, self.mission.clock.start_timeout_s)

    def _handle(self, kind: str, item: Any) -> None:
        if kind == "worker_up":
            self._worker_up(item)
        elif kind == "worker_down":
            self._worker_down(item)
        elif kind == "crashed" and item in self.flying:
            self._leave_swarm(item, reason="it crashed", land=False)
        elif kind == "radio_landed" and item in self.flying and self.stage in ("takeoff", "phase", "settling"):
            # (landing: the swarm is on its way down already, and a worker revoked for it is silent by design)
            self._leave_swarm(item, reason="its setpoints stopped and the radio manager landed it", land=False)
        elif kind == "command":
            if not item.claim("running"):
                return  # its asker has been told it failed
            item.reply = self._command(item)
            self.status = self._status_report()
            item.done.set()

    def run(self) -> int:
        period = self.mission.clock.dt_s
        next_step = time.monotonic()
        # lockstep: everything that may issue a radio command waits for an open tick, so that the command
        # is tagged with it and the sim steps its physics only once the command is on air
        backlog: deque[tuple[str, Any]] = deque()
        while not self.rt.stopping and self.stage != "done":
            try:
                kind, item = self.events.get(timeout=0.005 if self.pending is not None else 0.02)
            except queue.Empty:
                kind, item = "", None
            if kind == "tick":
                self.pending = _PendingTick(item, time.monotonic())  # replaces one the sim timed out on
            elif kind:
                backlog.append((kind, item))
            if not self.lockstep or self.pending is not None:
                while backlog:
                    self._handle(*backlog.popleft())
            if self.lockstep:
                self._service_tick()
            elif time.monotonic() >= next_step:
                self.step(time.time())
                next_step += period
            if time.monotonic() - self.last_status >= STATUS_PERIOD_S:
                self.last_status = time.monotonic()
                self._put(keys.STATUS, self.status)
        if self.stage != "done":  # stopped by a signal: land what flies, say so
            self.log.info("stopping: every drone lands")
            if self.stage == "phase":
                self._record_phase("aborted", converged=False)
            # in the final descent of a completed mission a stop changes nothing (as gs land does then)
            self._land_all(completed=self.completed if self.stage in ("settling", "landing") else False)
            self._finish()
        return 0 if self.completed else 1


def run(options: SequencerOptions) -> int:
    """The sequencer process; exit code 0 when the mission completed, 1 when it did not."""
    mission = load_mission(options.mission)
    text = Path(options.mission).read_text(encoding="utf-8")
    torch.set_num_threads(1)  # its tensors are small: a pool of threads only adds wake-ups on a shared machine
    warm_metrics(mission)
    with ProcessRuntime("sequencer", options.bus, log_level=options.log_level) as rt:
        sequencer = Sequencer(rt, mission, options, text)
        sequencer.wire()
        return sequencer.run()
