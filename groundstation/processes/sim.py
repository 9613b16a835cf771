"""`gs sim MISSION`: the simulated room. Virtual Crazyflies, obstacles, motion capture, the lockstep clock.

Builds the mission's World (groundstation.simulation.build_world); takes the
mock radio's deliveries from sim/air/* and injects them (delivered when sim
time passes their arrival); serves CRTP over UDP (udp_base_port + i) when the
mission flies the cflib driver; publishes mocap/frame (MocapEmitter: rate,
noise, dropout), sim/clock (ClockTick), sim/truth (once per tick) and gs/events
(crashes; in lockstep, a tick that went on without every answer: tick_timeout).

Lockstep (docs/runtime.md "Lockstep"): tick k is published when the world stands
at t_k, after every mocap frame up to t_k; the sim waits (TickBarrier) for the
radio's acks of every expected drone and for the sequencer, then steps physics
over [t_k, t_k + dt) publishing that interval's frames, and opens tick k + 1.
Realtime: sim_backend.RealTimeLoop steps at wall-clock speed; ticks and truth
are published at the planner rate for information.
"""

from __future__ import annotations

import math
import threading
import time
from dataclasses import dataclass

from drivers.mock_radio import AirBurst, AirPacket
from groundstation.bus import keys
from groundstation.bus.payloads import ClockTick, Event, SimTruth, TickAck
from groundstation.bus.subscriber import LivelinessWatcher, Subscription, subscribe
from groundstation.errors import InputError
from groundstation.mission import Mission, load_mission
from groundstation.processes.common import BusOptions, ProcessRuntime, Publishers, dropped_total, resolve_lockstep
from groundstation.simulation import Missing, TickBarrier, build_world, mocap_config, tick_steps
from groundstation.tracking import RoomCatalog
from sim_backend.mocap import MocapEmitter
from sim_backend.mocap_publisher import MocapPublisher
from sim_backend.realtime import RealTimeLoop
from sim_backend.udp_link import CrtpUdpServer
from sim_backend.world import World

WAIT_SLICE_S = 0.1  # how often a wait re-checks for a stop request


@dataclass(frozen=True)
class SimOptions:
    """wait_for: process names (gs/alive/<name>) to wait for before the first tick, at most start_timeout_s;
    tick_timeout_s: None = the mission's clock.tick_timeout_s; max_ticks: stop after this many (None: run on)."""

    mission: str
    bus: BusOptions
    lockstep: bool | None = None
    seed: int = 0
    wait_for: tuple[str, ...] = ("radio", "tracker", "sequencer")
    start_timeout_s: float = 30.0
    tick_timeout_s: float | None = None
    max_ticks: int | None = None
    log_level: str = "info"


def run(options: SimOptions) -> int:
    mission = load_mission(options.mission)
    if not mission.drivers.sim:
        raise InputError("this mission flies real drones (drivers.sim: false): there is nothing to simulate",
                         where="drivers.sim")
    for name in options.wait_for:
        try:
            keys.check_name(name, "process")
        except ValueError as exc:
            raise InputError(str(exc), where="--wait-for") from None
    lockstep = resolve_lockstep(options.lockstep, mission.clock.mode)
    with ProcessRuntime("sim", options.bus, log_level=options.log_level) as rt:
        sim = SimProcess(rt, mission, options, lockstep)
        sim.run()
    return 0


class SimProcess:
    """The shell around World, MocapEmitter and TickBarrier."""

    def __init__(self, rt: ProcessRuntime, mission: Mission, options: SimOptions, lockstep: bool) -> None:
        self.rt, self.mission, self.options, self.lockstep = rt, mission, options, lockstep
        self.log = rt.log
        session = rt.session
        mock = mission.drivers.radio.driver == "mock"
        self.world: World = build_world(mission, RoomCatalog.from_mission(mission), mock_radio=mock)
        self.steps_per_tick = tick_steps(mission)
        self.dt_tick = self.steps_per_tick / mission.clock.physics_hz
        self.tick_timeout_s = options.tick_timeout_s or mission.clock.tick_timeout_s
        self.emitter = MocapEmitter(mocap_config(mission, options.seed)) if mission.drivers.mocap.source == "sim" \
            else None
        self.out = Publishers(session, lockstep=lockstep)
        self.mocap = MocapPublisher(session, block=lockstep)  # lockstep: every frame arrives (BLOCK)
        self.tick = 0
        self.timeouts = 0
        self.crashes_published = 0
        self.air = {"injected": 0, "late": 0, "unroutable": 0, "wrong_channel": 0}
        self._warned: set[str] = set()
        self.barrier = TickBarrier(mission.drone_names)
        self.cond = threading.Condition()
        self.subs: list[Subscription] = []
        if mock:
            # direct: the air packets are injected before the radio's ack that follows them is counted
            self.subs.append(subscribe(session, keys.ALL_AIR, AirBurst, self._on_air,  # type: ignore[arg-type]
                                       direct=True))
        else:
            self._serve_udp()
        self.subs += [subscribe(session, keys.RADIO_ACK, TickAck, self._on_ack, direct=True),
                      subscribe(session, keys.SEQUENCER_ACK, TickAck, self._on_ack, direct=True)]
        self.watchers = [LivelinessWatcher(session, keys.ALL_ALIVE, self._on_token),
                         LivelinessWatcher(session, keys.ALL_PROCESSES, self._on_token)]
        rt.announce()

    def _serve_udp(self) -> None:
        server = CrtpUdpServer(base_port=self.mission.drivers.udp_base_port)
        try:
            for cf in self.world.crazyflies.values():  # mission order: drone i on udp_base_port + i
                server.add(cf)
        except OSError as exc:
            server.close()
            raise InputError(str(exc), where="drivers.udp_base_port") from exc
        server.start()
        self.rt.on_exit(server.close)
        self.log.info("CRTP over UDP on 127.0.0.1:%d-%d", server.base_port, server.base_port + len(self.world.crazyflies) - 1)

    # -- bus callbacks (zenoh's threads) ------------------------------------------------------------
    def _warn_once(self, what: str, message: str, *args: object) -> None:
        if what not in self._warned:
            self._warned.add(what)
            self.log.warning(message + " (further ones are only counted)", *args)

    def _on_air(self, key: str, burst: AirBurst) -> None:
        for packet in burst.packets:
            self._inject(key, packet)

    def _inject(self, key: str, packet: AirPacket) -> None:
        if keys.channel_of_air(key) != packet.channel:
            self.air["wrong_channel"] += 1
            self._warn_once("channel", "dropping an air packet on %s that says channel %d", key, packet.channel)
            return
        # late: the physics step that should have delivered it (the first at or after its arrival) has run
        late = math.ceil(packet.arrival * self.world.config.physics_hz - 1e-6) < self.world.step_count
        if not self.world.radio.inject(packet):  # type: ignore[union-attr]
            self.air["unroutable"] += 1
            self._warn_once("unroutable", "dropping an air packet for address %010X on channel %d: no such drone",
                            packet.address, packet.channel)
            return
        self.air["injected"] += 1
        if late:
            self.air["late"] += 1
            self.log.debug("late air packet %s for %010X: arrival %.4f s, the world is at %.4f s", packet.raw.hex(),
                           packet.address, packet.arrival, self.world.time)

    def _on_ack(self, key: str, ack: TickAck) -> None:
        with self.cond:
            self.barrier.ack(ack)
            self.cond.notify_all()

    def _on_token(self, key: str, alive: bool) -> None:
        with self.cond:
            self.barrier.token(key, alive)
            self.cond.notify_all()
        self.log.debug("%s %s", key, "appeared" if alive else "vanished")

    # -- the world ----------------------------------------------------------------------------------
    def _after_step(self, world: World) -> None:
        if self.emitter is not None:
            for frame in self.emitter.poll(world):
                self.mocap.publish(frame)
        for crash in world.crash_events[self.crashes_published:]:
            self.out.publish(keys.EVENTS, Event(
                kind="crash", stamp_s=crash.time, source="sim", drone=crash.drone,
                message=f"{crash.drone} crashed into {crash.other} ({crash.kind}, {crash.distance:.2f} m apart)",
                data={"other": crash.other, "kind": crash.kind, "distance_m": crash.distance}))
            self.log.warning("t=%.3f s: %s crashed into %s (%s)", crash.time, crash.drone, crash.other, crash.kind)
        self.crashes_published = len(world.crash_events)

    def _publish_tick(self) -> None:
        t = self.world.time
        self.out.publish(keys.SIM_CLOCK, ClockTick(tick=self.tick, t_s=t, dt_s=self.dt_tick))
        crazyflies = self.world.crazyflies.values()
        self.out.publish(keys.SIM_TRUTH, SimTruth(tick=self.tick, t_s=t, positions={cf.name: cf.position for cf in crazyflies},
                                                  crashed=[cf.name for cf in crazyflies if cf.crashed]))

    # -- running ------------------------------------------------------------------------------------
    def run(self) -> None:
        self._wait_for_start()
        if self.rt.stopping:
            return
        self._after_step(self.world)  # the frame at t = 0
        if self.lockstep:
            self._run_lockstep()
        else:
            self._run_realtime()
        self.log.info("stopping at tick %d, t=%.2f s: %d tick timeouts, %d stale acks; air packets %s; "
                      "%d malformed payloads dropped %s; %d crashes", self.tick, self.world.time, self.timeouts,
                      self.barrier.stale_acks, self.air, dropped_total(*self.subs),
                      {k: n for sub in self.subs for k, n in sub.dropped.items()}, len(self.world.crash_events))

    def _wait_for_start(self) -> None:
        wanted = self.options.wait_for
        deadline = time.monotonic() + self.options.start_timeout_s
        if wanted:
            self.log.info("waiting for %s (at most %.0f s; --wait-for changes who)", ", ".join(wanted),
                          self.options.start_timeout_s)
        with self.cond:
            while not self.rt.stopping:
                absent = [p for p in wanted if not self.barrier.present(p)]
                remaining = deadline - time.monotonic()
                if not absent:
                    return
                if remaining <= 0:
                    self.log.warning("starting without %s: not there after %.0f s", ", ".join(absent),
                                     self.options.start_timeout_s)
                    return
                self.cond.wait(min(remaining, WAIT_SLICE_S))

    def _run_lockstep(self) -> None:
        max_ticks = self.options.max_ticks
        while not self.rt.stopping and (max_ticks is None or self.tick < max_ticks):
            with self.cond:
                self.barrier.open(self.tick)
            self._publish_tick()
            if not self._wait_for_answers():
                return
            for _ in range(self.steps_per_tick):
                self.world.step()
                self._after_step(self.world)
            self.tick += 1

    def _wait_for_answers(self) -> bool:
        """Until tick `self.tick` is answered (True), its timeout passed (True, reported) or a stop request (False)."""
        # tick 0 waits for the takeoff too: the sequencer holds it up to clock.start_timeout_s
        timeout_s = self.tick_timeout_s + (self.mission.clock.start_timeout_s if self.tick == 0 else 0.0)
        deadline = time.monotonic() + timeout_s
        with self.cond:
            while not self.barrier.complete:
                if self.rt.stopping:
                    return False
                remaining = deadline - time.monotonic()
                if remaining <= 0:
                    missing = self.barrier.missing()
                    break
                self.cond.wait(min(remaining, WAIT_SLICE_S))
            else:
                return True
        self._timed_out(timeout_s, missing)  # outside the lock: the ack callbacks wait on it
        return True

    def _timed_out(self, waited_s: float, missing: Missing) -> None:
        """Going on without every answer: the run from here depends on the host's speed, so say so where the
        operator and the run summary see it, not only in this log."""
        self.timeouts += 1
        message = (f"tick {self.tick} (t={self.world.time:.2f} s): no answer after {waited_s:.1f} s from "
                   f"{missing.describe()}; going on")
        self.log.warning("%s", message)
        self.out.publish(keys.EVENTS, Event(kind="tick_timeout", stamp_s=self.world.time, source="sim", message=message,
                                            data={"tick": self.tick, "waited_s": waited_s, **missing.data()}))

    def _run_realtime(self) -> None:
        def on_step(world: World) -> None:
            self._after_step(world)
            if world.step_count % self.steps_per_tick == 0:
                self.tick += 1
                self._publish_tick()

        self._publish_tick()
        loop = RealTimeLoop(self.world, on_step=on_step, wake_period_s=1.0 / self.mission.drivers.mocap.rate_hz)
        loop.start()
        try:
            while not self.rt.stopping and loop.error is None:
                if self.options.max_ticks is not None and self.tick >= self.options.max_ticks:
                    break
                self.rt.wait(WAIT_SLICE_S)
        finally:
            loop.stop()
        if loop.error is not None:
            raise loop.error
