"""`gs radio MISSION`: the radio manager. Setpoints and commands from the bus -> CRTP packets -> radio driver.

Subscribes swarm/*/setpoint (Setpoint), radio/cmd (RadioCommand), mocap/frame
(poses to forward as external pose), sim/clock (its clock), and, for the order of
a lockstep tick's traffic, the swarm/alive/* tokens, gs/alive/sequencer and
sequencer/ack. Publishes
sim/air/<channel> (mock radio: the packets' deliveries, for the sim),
radio/ack (lockstep: after the air packets they cover, from this session),
radio/stats, gs/events (emergency, watchdog). The core is
groundstation.radio.RadioManager; docs/runtime.md has the rules.
"""

from __future__ import annotations

import logging
from collections.abc import Callable
from dataclasses import dataclass, field

from drivers.mocap_frame import MocapFrame
from groundstation.bus import keys
from groundstation.bus.codec import PayloadError
from groundstation.bus.payloads import ClockTick, RadioCommand, Setpoint, TickAck
from groundstation.bus.subscriber import LivelinessWatcher, subscribe
from groundstation.mission import load_mission
from groundstation.processes.common import BusOptions, ProcessRuntime, Publishers, dropped_total, resolve_lockstep
from groundstation.processes.work_queue import WorkQueue
from groundstation.radio import Outbox, PositionFold, RadioManager, RadioManagerConfig


@dataclass(frozen=True)
class RadioOptions:
    mission: str
    bus: BusOptions
    lockstep: bool | None = None
    seed: int = 0
    pose_hz: float = 25.0
    stats_period_s: float = 0.5
    require_takeoff: bool = True
    broadcast_repeats: int = 3
    fallback_lead: PositionFold = field(default_factory=PositionFold)
    log_level: str = "info"


def run(options: RadioOptions) -> int:
    mission = load_mission(options.mission)
    lockstep = resolve_lockstep(options.lockstep, mission.clock.mode)
    config = RadioManagerConfig(lockstep=lockstep, require_takeoff=options.require_takeoff, pose_hz=options.pose_hz,
                                stats_period_s=options.stats_period_s, broadcast_repeats=options.broadcast_repeats,
                                fallback_lead=options.fallback_lead,
                                tick_wait_s=mission.clock.tick_timeout_s / 2,  # before the sim's own timeouts
                                start_wait_s=mission.clock.start_timeout_s)
    with ProcessRuntime("radio", options.bus, log_level=options.log_level) as rt:
        manager = RadioManager(mission, config, seed=options.seed)
        rt.on_exit(manager.close)
        # realtime: behind its inputs, the radio sends the newest pose and each drone's newest setpoint only
        work: WorkQueue[tuple[str, str, object]] = WorkQueue(None if lockstep else _superseding)

        def enqueue(kind: str):
            return lambda key, payload: work.put((kind, key, payload))

        # direct: one queue in arrival order (the frame of t_k before sim/clock k, as the sim sent them)
        subs = [subscribe(rt.session, key, payload_type, enqueue(kind), direct=True) for key, payload_type, kind in (
            (keys.ALL_SETPOINTS, Setpoint, "setpoint"), (keys.RADIO_CMD, RadioCommand, "command"),
            (keys.MOCAP_FRAME, MocapFrame, "frame"), (keys.SIM_CLOCK, ClockTick, "tick"),
            (keys.SEQUENCER_ACK, TickAck, "sequencer_ack"))]
        # held for the process's life (a watcher that is dropped stops watching)
        _watchers = [LivelinessWatcher(rt.session, key_expr, lambda key, up, kind=kind: work.put((kind, key, up)))
                    for key_expr, kind in ((keys.ALL_ALIVE, "token"), (keys.process_alive("sequencer"), "sequencer"))]
        out = Publishers(rt.session, lockstep=lockstep)
        rt.announce()
        rt.log.info("%s radio for %d drones on %s (%s)", mission.drivers.radio.driver, len(manager.drones),
                    ", ".join(manager.radios), "lockstep" if lockstep else "realtime")
        handlers = {
            "setpoint": lambda key, sp: manager.on_setpoint(keys.drone_of_setpoint(key), sp),
            "command": lambda key, cmd: manager.on_command(cmd),
            "frame": lambda key, frame: manager.on_frame(frame),
            "tick": lambda key, tick: manager.on_tick(tick),
            "token": lambda key, up: manager.on_token(keys.drone_of_alive(key), up),
            "sequencer": lambda key, up: manager.on_sequencer(up),
            "sequencer_ack": lambda key, ack: manager.on_sequencer_ack(ack),
        }
        guard = InputGuard(manager, rt.log)

        while not rt.stopping:
            for kind, key, payload in work.take(timeout=0.05):
                _publish(out, guard.run(kind, lambda: handlers[kind](key, payload)))
            _publish(out, guard.run("poll", lambda: manager.poll(dropped_total(*subs))))
        dropped = {k: n for sub in subs for k, n in sub.dropped.items()}
        rt.log.info("%d malformed payloads dropped %s, %d refused by the radio manager; %d frames and setpoints "
                    "left out behind newer ones", dropped_total(*subs), dropped, manager.bad, work.left_out)
    return 0


class InputGuard:
    """A payload that decoded can still carry values whose consequences no payload can (a clock tick at 1e12 s:
    every radio/stats stamp after it). The step that handles it is dropped and counted (manager.bad), logged once
    a kind, and the radio flies on."""

    def __init__(self, manager: RadioManager, log: logging.Logger) -> None:
        self.manager = manager
        self.log = log
        self.refused: set[str] = set()

    def run(self, kind: str, step: Callable[[], Outbox]) -> Outbox:
        try:
            return step()
        except PayloadError as exc:
            self.manager.bad += 1
            if kind not in self.refused:
                self.refused.add(kind)
                self.log.error("a %s led to a payload out of range, dropped (further ones are only counted): %s",
                               kind, exc)
            return Outbox()


def _superseding(item: tuple[str, str, object]) -> tuple[str, str] | None:
    """What makes a queued item stale: a newer frame, or a newer setpoint on the same key; nothing else."""
    kind, key, _ = item
    return (kind, key) if kind in ("frame", "setpoint") else None


def _publish(out: Publishers, outbox: Outbox) -> None:
    for key, data in outbox.messages:
        out.put(key, data)
