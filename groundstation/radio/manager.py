"""The radio manager's core: bus payloads in, CRTP packets on a RadioDriver out, and what to publish back.

    manager = RadioManager(mission, RadioManagerConfig(lockstep=True), seed=0)
    outbox = manager.on_setpoint("cf1", setpoint)     # -> sim/air/<channel> packets, then radio/ack
    outbox = manager.on_command(command)              # radio/cmd: takeoff, land, go_to, stop, emergency
    outbox = manager.on_frame(frame)                  # external poses (packed, broadcast) at pose_hz
    outbox = manager.on_tick(tick)                    # lockstep clock
    outbox = manager.on_token("cf1", alive=False)       # swarm/alive/<id>: whom a lockstep tick waits for
    outbox = manager.on_sequencer(alive=True)         # gs/alive/sequencer, and its TickAck: on_sequencer_ack
    outbox = manager.poll(dropped_payloads=n)         # idle turn: overdue ticks, realtime radio/stats

Driver (mission drivers.radio.driver): mock -> MockRadioDriver over a RadioMedium
whose deliveries to the sim's drones come back from `take_relayed()` and go out
as AirPacket bytes on sim/air/<channel>; cflib -> CflibRadioDriver on the
robots' radio:// URIs, or on udp://127.0.0.1:<udp_base_port + i> when
drivers.sim is true (the sim's CRTP-over-UDP endpoints).

Lockstep order: setpoints and commands tagged with tick k are held until the sim
opened k (sim/clock), every drone whose swarm/alive token was present then has
answered, and the sequencer (while gs/alive/sequencer lives) has acknowledged k
and all the commands it says it tagged with k have come (a vanished token is not
waited for; after tick_wait_s of wall time the tick goes out with what it has).
Then they go on air in one canonical order: the tick's poses, its commands in
arrival order, its setpoints in mission order, then one radio/ack naming the
drones. The order in which the workers' messages
happen to arrive therefore never changes the shared dongle's queue or the mock
radio's random draws: a lockstep run is reproducible.

Clock: in lockstep, traffic answering tick k is sent at t_k (sim time; the
mock's arrival times are t_k + air time + latency, delivered during tick k's
physics), and so are the external poses (those of the frame at t_k, when
pose_hz makes them due); in realtime, the sim time estimated from the latest
mocap frame / clock tick plus the wall time since, poses as frames come.

Packets: a Setpoint becomes a FullStateSetpoint (position, velocity,
acceleration, yaw as a quaternion) on the drone's own link, if its FlightGate
allows; beyond the int16 range of its fields (|p| > 32.767 m) a PositionSetpoint
with the feedforward folded into its position (PositionFold). Commands for every
drone (drones = []) are broadcast on each radio's FFE7E7E7E7 link,
`broadcast_repeats` times (no acknowledgement on broadcast, as Crazyswarm
repeats them); for named drones, one unicast each. Every
high-level command is preceded by notify-setpoints-stop so that it takes over
from streaming at once. emergency sends both emergency-stop forms (supervisor
and the older localization one).

Latency: for each setpoint, its mocap frame's stamp -> arrival at the drone
(mock) or send (cflib), mission-clock ms, per link and per radio over each
window and over the run (RadioStats.frame_latency_ms_*, run_frame_latency_ms_*).
In realtime, over the run also by stage (RadioStats.run_stages): tracking = until
the worker's cycle read the states (Unix time Setpoint.stamp_s, on the one clock
the processes of a host share), planning = Setpoint.planning_ms, delivery = the
rest (the bus to this process, its queue, the air); and of planning, the CPU time
the worker's planning thread had (Setpoint.planning_cpu_ms), the rest of it being
the wait for a core.
In lockstep a window holds whole ticks: it closes when the sim opens the tick
at its end, before that tick's traffic, so its counts never depend on how the
bus batched the messages.
"""

from __future__ import annotations

import logging
import math
import threading
import time
from collections.abc import Callable
from dataclasses import dataclass, field

from drivers.crtp import (CrtpPacket, EmergencyStop, ExternalPose, FullStateSetpoint, GoTo, HighLevelStop, Land,
                          NotifySetpointsStop, PackedPose, PositionSetpoint, Takeoff, pack_poses)
from drivers.link import Link, LinkError, RadioDriver
from drivers.mocap_frame import MocapFrame
from drivers.mock_radio import (MAX_BURST, AirBurst, AirPacket, LinkConditions, MockRadioConfig, MockRadioDriver,
                               RadioMedium)
from drivers.uri import BROADCAST_ADDRESS, RadioUri
from groundstation.bus import keys
from groundstation.bus.payloads import ClockTick, Event, LinkStats, Payload, RadioCommand, RadioStats, Setpoint, TickAck
from groundstation.errors import InputError
from groundstation.mission import Mission, RadioLink
from groundstation.radio.flight_gate import FlightGate, land_duration_s
from groundstation.radio.geofence import Fenced, Geofence, Vec3
from groundstation.radio.latency import LatencySamples, StageSamples
from groundstation.runtime.clock_estimate import ClockEstimate

log = logging.getLogger("gs.radio")

UDP_HOST = "127.0.0.1"
GO_TO_SPEED = 0.5  # m/s: the duration of a go_to that names none


@dataclass(frozen=True)
class PositionFold:
    """The velocity and acceleration feedforward of a setpoint folded into the position of a position-only one.

    A position controller a = a_ref + kp (p_ref - p) + kd (v_ref - v) given only p' and no feedforward gives
    a = kp (p' - p) - kd v, the same command for p' = p_ref + (kd / kp) v_ref + a_ref / kp: velocity_s = kd / kp,
    acceleration_s2 = 1 / kp. The defaults are the virtual firmware's gains (sim_backend.crazyflie: kp 6, kd 4.5);
    a Crazyflie's PID position controller (velocity setpoint = Kp (p_ref - p) + v_ref) folds exactly with
    velocity_s = 1 / Kp (its posCtlPid.xKp parameter) and no acceleration term."""

    velocity_s: float = 0.75
    acceleration_s2: float = 1.0 / 6.0

    def __post_init__(self) -> None:
        for name, value in (("velocity_s", self.velocity_s), ("acceleration_s2", self.acceleration_s2)):
            if not (math.isfinite(value) and value >= 0):
                raise InputError(f"expected a number >= 0, found {value!r}", where=f"--fallback-lead {name}")

    def position(self, position: Vec3, velocity: Vec3, acceleration: Vec3) -> Vec3:
        return tuple(float(p + self.velocity_s * v + self.acceleration_s2 * a)  # type: ignore[return-value]
                     for p, v, a in zip(position, velocity, acceleration))


@dataclass(frozen=True)
class RadioManagerConfig:
    """lockstep: acknowledge ticks; require_takeoff: see FlightGate; pose_hz: external-pose rate (0: none);
    stats_period_s: radio/stats period on the manager's clock; broadcast_repeats: sends per broadcast command;
    tick_wait_s: wall time a lockstep tick's traffic waits for missing drones before it goes out anyway;
    start_wait_s: how much longer tick 0 waits (the sequencer holds it for the takeoff: clock.start_timeout_s);
    fallback_lead: (s, s^2) by which a position-only setpoint leads the reference's velocity and acceleration
    where the full-state setpoint cannot carry it (see PositionFold)."""

    lockstep: bool
    require_takeoff: bool = True
    pose_hz: float = 25.0
    stats_period_s: float = 0.5
    broadcast_repeats: int = 3
    watchdog_s: float = 0.5
    tick_wait_s: float = 5.0
    start_wait_s: float = 0.0
    fallback_lead: PositionFold = field(default_factory=PositionFold)

    def __post_init__(self) -> None:
        if not (math.isfinite(self.pose_hz) and self.pose_hz >= 0):
            raise InputError(f"expected a rate >= 0 Hz, found {self.pose_hz!r}", where="--pose-hz")
        if not (math.isfinite(self.stats_period_s) and self.stats_period_s > 0):
            raise InputError(f"expected a positive number of seconds, found {self.stats_period_s!r}", where="--stats-period")
        if self.broadcast_repeats < 1:
            raise InputError(f"expected at least 1, found {self.broadcast_repeats!r}", where="--broadcast-repeats")


class Outbox:
    """What to publish, in order: (key, bytes). Air packets come before the ack that covers them.

    The air packets of one channel put one after another (other channels' between them, but no other message)
    travel as one AirBurst, where the first of them was: nothing moves past a message put after it.
    """

    def __init__(self) -> None:
        self._items: list[tuple[str, bytes | list[AirPacket]]] = []
        self._bursts: dict[str, list[AirPacket]] = {}  # channel key -> its burst still open for more packets

    def air(self, packet: AirPacket) -> None:
        key = keys.air(packet.channel)
        burst = self._bursts.get(key)
        if burst is None or len(burst) == MAX_BURST:
            burst = self._bursts[key] = []
            self._items.append((key, burst))
        burst.append(packet)

    def put(self, key: str, payload: Payload) -> None:
        self._items.append((key, payload.encode()))
        self._bursts.clear()

    def extend(self, other: Outbox) -> None:
        self._items.extend(other._items)
        self._bursts = dict(other._bursts) if other._items else self._bursts

    @property
    def messages(self) -> list[tuple[str, bytes]]:
        return [(key, item if isinstance(item, bytes) else AirBurst(tuple(item)).encode()) for key, item in self._items]

    def __bool__(self) -> bool:
        return bool(self._items)


@dataclass
class _Window:
    """One link's counters since the last radio/stats."""

    sent: int = 0
    delivered: int = 0
    refused: int = 0
    setpoints: int = 0
    suppressed: int = 0
    fenced: int = 0
    latency: LatencySamples = field(default_factory=LatencySamples)
    frame_latency: LatencySamples = field(default_factory=LatencySamples)


@dataclass
class _Drone:
    name: str
    uri: str  # the link's URI (radio:// or udp://)
    radio: RadioUri  # the mission's radio URI (its address's last byte is the packed-pose id)
    link: Link
    radio_key: str
    gate: FlightGate
    window: _Window = field(default_factory=_Window)
    outside: bool = False  # its last setpoint was held at the geofence (one event per excursion)
    errors_told: int = 0  # the link's errors a link_error event has reported
    errors_told_t: float | None = None  # when (a failing link raises one event every LINK_ERROR_EVERY_S)


@dataclass
class _TickTraffic:
    """A lockstep tick's setpoints (by drone) and tagged commands, held until the tick is complete."""

    first_wall: float
    setpoints: dict[str, Setpoint] = field(default_factory=dict)
    commands: list[RadioCommand] = field(default_factory=list)
    sequencer_commands: int | None = None  # from the sequencer's ack of the tick; None: not acked yet


@dataclass
class _Radio:
    """One dongle on one channel and data rate (or every UDP endpoint): its broadcast link, drones and budget."""

    key: str
    broadcast: Link | None
    drones: list[str]
    budget_pps: float | None
    packets: int = 0


LINK_ERROR_EVERY_S = 10.0  # a link that goes on failing (an unplugged dongle calls back in a loop): one event so often
IDLE_WATCH_S = 0.1  # realtime: the idle turn runs the watchdogs when no tick or frame has for this long
CLOCK_LEAP_S = 1.0  # realtime: a stamp this far ahead of the clock's wall-time estimate is not taken (RadioClock)
TICK_LEAD = 100  # ticks past the newest opened one that lockstep traffic may be tagged with (see _far_tick)
LATENCY_RANGE_MS = (-1000.0, 60_000.0)  # a mocap-to-drone latency outside this is two clocks, not a delay


def _a_latency(ms: float) -> bool:
    return LATENCY_RANGE_MS[0] <= ms <= LATENCY_RANGE_MS[1]


ERROR_CHARS = 200  # of a link error's message in radio/stats (cflib's may end in a traceback)


def _first_line(message: str | None) -> str | None:
    return None if message is None else (message.strip().splitlines() or [""])[0][:ERROR_CHARS]


def link_uri(mission: Mission, name: str) -> str:
    """The URI the radio manager opens for drone `name`: its radio URI, or the sim's udp:// endpoint (cflib + sim)."""
    robot = mission.robots[name]
    if mission.drivers.radio.driver == "cflib" and mission.drivers.sim:
        return f"udp://{UDP_HOST}:{mission.udp_port(name)}"
    return robot.uri


def radio_links(mission: Mission) -> dict[int, RadioLink]:
    """Each dongle's settings: mission drivers.radio.radios, or the defaults for every dongle the URIs use."""
    given = mission.drivers.radio.radios
    if given is not None:
        return {r.id: r for r in given}
    return {d: RadioLink(id=d) for d in sorted({r.radio_uri.dongle for r in mission.drones})}


def _yaw_quaternion(yaw: float) -> tuple[float, float, float, float]:
    return (0.0, 0.0, math.sin(yaw / 2.0), math.cos(yaw / 2.0))


class RadioClock:
    """The manager's notion of now, on the mission clock (see the module docstring)."""

    def __init__(self, lockstep: bool, tick_dt_s: float, wall: Callable[[], float] = time.monotonic) -> None:
        self.lockstep = lockstep
        self.tick_dt_s = tick_dt_s
        self._wall = wall
        self._tick_times: dict[int, float] = {}
        self._latest_tick_t: float | None = None
        self._estimate = ClockEstimate(wall)

    def on_tick(self, tick: ClockTick) -> bool:
        """False (and not heard) when the tick is a realtime jump ahead (see _hear)."""
        if not self._hear(tick.t_s):
            return False
        self.tick_dt_s = tick.dt_s
        self._tick_times[tick.tick] = tick.t_s
        self._tick_times.pop(tick.tick - 100, None)
        self._latest_tick_t = tick.t_s if self._latest_tick_t is None else max(self._latest_tick_t, tick.t_s)
        return True

    def on_frame(self, t: float) -> bool:
        """False (and not heard) when the frame's time is a realtime jump ahead (see _hear)."""
        return self._hear(t)

    def _hear(self, t: float) -> bool:
        # realtime: the clock never runs backwards, so one stamp far ahead of wall time (a bogus tick at 1e12 s,
        # a mocap source whose clock leapt) would hold it there for good, every drone's silence negative and
        # every statistics stamp out of range; such a stamp is not taken (lockstep ticks may run ahead of wall
        # time: the sim steps as fast as the planners answer)
        ahead = self._estimate.ahead_s(t)
        if not self.lockstep and ahead is not None and ahead > CLOCK_LEAP_S:
            return False
        self._estimate.heard(t)
        return True

    def wall(self) -> float:
        """Wall-clock seconds (monotonic): only for safety timeouts, never for mission time."""
        return self._wall()

    def tick_time(self, tick: int) -> float:
        """t_k of tick k: as the sim published it, else k dt."""
        return self._tick_times.get(tick, tick * self.tick_dt_s)

    def now(self) -> float:
        if self.lockstep:
            return self._latest_tick_t or 0.0
        return self._estimate.now()  # 0 before the sim was heard: delivered at its next step


class RadioManager:
    """Links to every drone of the mission and the rules above. One thread calls it (the process's main loop)."""

    def __init__(self, mission: Mission, config: RadioManagerConfig, *, seed: int = 0,
                 driver: RadioDriver | None = None, wall: Callable[[], float] = time.monotonic,
                 unix: Callable[[], float] = time.time) -> None:
        self.mission = mission
        self.config = config
        self.geofence = Geofence.of(mission)
        self.clock = RadioClock(config.lockstep, mission.clock.dt_s, wall)
        self._unix = unix  # the workers' clock in realtime (Setpoint.stamp_s): for the latency's stages
        self._send_time = 0.0
        self.medium: RadioMedium | None = None
        dongles = radio_links(mission)
        if driver is not None:
            self.driver = driver
        elif mission.drivers.radio.driver == "mock":
            self.medium = RadioMedium(lambda: self._send_time, MockRadioConfig(seed=seed))
            for d, link in dongles.items():
                self.medium.set_dongle(d, packets_per_s=link.packets_per_s, conditions=LinkConditions(
                    loss=link.loss, latency_s=link.latency_ms / 1000.0, jitter_s=link.jitter_ms / 1000.0))
            for robot in mission.drones:
                self.medium.register_remote(robot.uri)
            self.driver = MockRadioDriver(self.medium)
        else:
            from drivers.cflib_radio import CflibRadioDriver  # optional extra: imported only when flown with cflib

            self.driver = CflibRadioDriver()
        self.drones: dict[str, _Drone] = {}
        self.radios: dict[str, _Radio] = {}
        try:
            self._open_links(mission, dongles)
        except LinkError as exc:
            self.driver.close()
            raise InputError(str(exc), where="drivers.radio") from exc
        self.bad = 0  # payloads refused here (wrong drone, unencodable, incomplete command)
        self.run_frame_latency = LatencySamples()
        self.run_stages = StageSamples()
        self._poses: dict[str, tuple[tuple[float, float, float], tuple[float, float, float, float]]] = {}
        self._next_pose_t: float | None = None
        self._latest_frame: MocapFrame | None = None
        self._last_stats_t: float | None = None
        self._dropped_payloads = 0  # the process's subscribers' count, as the last poll gave it
        self._warned: set[str] = set()
        self._alive: set[str] = set()  # drones with a swarm/alive token
        self._open_tick: int | None = None  # the newest tick the sim opened
        self._expected: set[str] = set()  # drones whose setpoints the open tick waits for
        self._pending: dict[int, _TickTraffic] = {}
        self._flushed_through = -1
        self._sequencer_alive = False
        self._wait_for_sequencer = False  # the open tick waits for the sequencer's ack
        self._watched_t = -math.inf  # when the watchdogs last ran (clock s)

    def _open_links(self, mission: Mission, dongles: dict[int, RadioLink]) -> None:
        for robot in mission.drones:
            uri = link_uri(mission, robot.name)
            radio = robot.radio_uri
            udp = uri.startswith("udp://")
            key = f"udp://{UDP_HOST}" if udp else f"radio://{radio.dongle}/{radio.channel}/{radio.datarate}"
            if key not in self.radios:
                broadcast = None if udp else self.driver.connect(f"{key}/{BROADCAST_ADDRESS:010X}")
                budget = None if udp else dongles[radio.dongle].packets_per_s
                self.radios[key] = _Radio(key, broadcast, [], budget)
            self.radios[key].drones.append(robot.name)
            gate = FlightGate(require_takeoff=self.config.require_takeoff, watchdog_s=self.config.watchdog_s,
                              land_after_s=mission.drivers.radio.land_after_silence_s or 0.0)
            self.drones[robot.name] = _Drone(robot.name, uri, radio, self.driver.connect(uri), key, gate)

    def close(self) -> None:
        """Close every link at once: a cflib link's close waits up to CLOSE_WAIT_S for its queued packets."""
        links = [d.link for d in self.drones.values()] + [r.broadcast for r in self.radios.values() if r.broadcast]
        closers = [threading.Thread(target=link.close, name=f"close {link.uri}") for link in links]
        for closer in closers:
            closer.start()
        for closer in closers:
            closer.join()
        self.driver.close()

    # -- sending ------------------------------------------------------------------------------------
    def _send(self, link: Link, packet: CrtpPacket, t: float, radio: _Radio, out: Outbox) -> list[AirPacket] | None:
        """The packet's deliveries (the mocked radio's; none observed with cflib), None when the link refused it."""
        self._send_time = t
        sent = link.send(packet)
        if sent:
            radio.packets += 1
        relayed = self.medium.take_relayed() if self.medium is not None else []
        for air in relayed:
            out.air(air)
        return relayed if sent else None

    def _unicast(self, drone: _Drone, packet: CrtpPacket, t: float, out: Outbox) -> list[AirPacket] | None:
        drone.window.sent += 1
        relayed = self._send(drone.link, packet, t, self.radios[drone.radio_key], out)
        if relayed is None:
            drone.window.refused += 1
            return None
        drone.window.delivered += len(relayed)
        for air in relayed:
            drone.window.latency.add(1000.0 * (air.arrival - t))
        return relayed

    def _broadcast(self, packet: CrtpPacket, t: float, out: Outbox, repeats: int) -> None:
        for radio in self.radios.values():
            if radio.broadcast is not None:
                for _ in range(repeats):
                    self._send(radio.broadcast, packet, t, radio, out)
            else:  # UDP has no broadcast address: one datagram per drone
                for name in radio.drones:
                    self._unicast(self.drones[name], packet, t, out)

    def _clock_leap(self, what: str, t: float) -> None:
        self.bad += 1
        self._warn_once("clock-leap", "a %s stamped %.6g s is more than %.0f s ahead of the radio's clock (%.6g s): "
                        "its time is not taken", what, t, CLOCK_LEAP_S, self.clock.now())

    def _warn_once(self, what: str, message: str, *args: object) -> None:
        if what not in self._warned:
            self._warned.add(what)
            log.warning(message + " (further ones are only counted)", *args)

    # -- inputs -------------------------------------------------------------------------------------
    def on_tick(self, tick: ClockTick) -> Outbox:
        """The sim opened tick k: its poses (the frame at t_k) go on air first, then the tick's buffered traffic."""
        if not self.clock.on_tick(tick):
            self._clock_leap("sim/clock tick", tick.t_s)
        out = self._watchdogs(self.clock.now())
        if not self.config.lockstep:
            return out
        # the window closes before tick k's own traffic: it holds whole ticks whatever the bus's batching
        out.extend(self._stats_due(tick.t_s))
        frame = self._latest_frame
        if self.config.pose_hz > 0 and frame is not None and self._pose_due(tick.t_s):
            self._send_poses(frame, tick.t_s, out)
        if self._open_tick is None or tick.tick > self._open_tick:
            self._open_tick = tick.tick
            self._expected = set(self._alive)
            self._wait_for_sequencer = self._sequencer_alive
            self._pending_tick(tick.tick)  # every tick is acknowledged, with traffic or without
        out.extend(self._flush_ready())
        return out

    def on_token(self, drone: str, alive: bool) -> Outbox:
        """swarm/alive/<drone> appeared or vanished: a vanished drone is no longer waited for."""
        if alive:
            self._alive.add(drone)
            return Outbox()
        self._alive.discard(drone)
        self._expected.discard(drone)
        return self._flush_ready()

    def on_sequencer(self, alive: bool) -> Outbox:
        """gs/alive/sequencer appeared or vanished: a lockstep tick waits for its ack only while it lives."""
        self._sequencer_alive = alive
        if not alive:
            self._wait_for_sequencer = False
        return self._flush_ready()

    def _far_tick(self, tick: int, what: str) -> bool:
        """Lockstep traffic tagged with a tick more than TICK_LEAD past the newest one the sim opened cannot be this
        run's (a worker answers the tick it was given, at most a tick or two before the radio hears it open):
        counted and dropped, or it would hold the flushing order at that tick for the rest of the run."""
        if tick <= (self._open_tick or 0) + TICK_LEAD:
            return False
        self.bad += 1
        self._warn_once(f"far-{what}", "dropping a %s for tick %d: the sim opened tick %s", what, tick, self._open_tick)
        return True

    def on_sequencer_ack(self, ack: TickAck) -> Outbox:
        """The sequencer is done with tick k and tagged `ack.commands` radio commands with it."""
        if self._far_tick(ack.tick, "sequencer ack"):
            return Outbox()
        if ack.tick > self._flushed_through:
            self._pending_tick(ack.tick).sequencer_commands = ack.commands
        return self._flush_ready()

    def on_setpoint(self, key_drone: str, sp: Setpoint) -> Outbox:
        """A Setpoint from swarm/<key_drone>/setpoint: on air now, or (lockstep, tagged) with the rest of its tick."""
        drone = self.drones.get(key_drone)
        if drone is None or sp.drone != key_drone:
            self.bad += 1
            self._warn_once(f"setpoint-{key_drone}", "dropping a setpoint on swarm/%s/setpoint for drone %r: "
                            "not a drone of this mission or not the key's drone", key_drone, sp.drone)
            return Outbox()
        if self.config.lockstep and sp.tick is not None:
            if self._far_tick(sp.tick, "setpoint"):
                return Outbox()
            self._pending_tick(sp.tick).setpoints[drone.name] = sp
            return self._flush_ready()
        out = Outbox()
        self._forward(drone, sp, self.clock.now(), out)
        return out

    def on_command(self, cmd: RadioCommand) -> Outbox:
        """radio/cmd: on air now (broadcast for every drone), or (lockstep, tagged) first in its tick's traffic."""
        if self.config.lockstep and cmd.tick is not None:
            if self._far_tick(cmd.tick, "radio command"):
                return Outbox()
            self._pending_tick(cmd.tick).commands.append(cmd)
            return self._flush_ready()
        out = Outbox()
        self._execute(cmd, self.clock.now(), out)
        return out

    # -- a lockstep tick's traffic ------------------------------------------------------------------
    def _pending_tick(self, tick: int) -> _TickTraffic:
        if tick not in self._pending:
            self._pending[tick] = _TickTraffic(first_wall=self.clock.wall())
        return self._pending[tick]

    def _flush_ready(self) -> Outbox:
        """Put on air every tick that is complete: late ones at once, the open one once every expected drone
        answered, later ones not before the sim opens them."""
        out = Outbox()
        for tick in sorted(self._pending):
            late = (self._open_tick is not None and tick < self._open_tick) or tick <= self._flushed_through
            if late or (tick == self._open_tick and self._complete(self._pending[tick])):
                self._flush(tick, out)
        return out

    def _complete(self, traffic: _TickTraffic) -> bool:
        if not self._expected <= set(traffic.setpoints):
            return False
        if not self._wait_for_sequencer:
            return True
        return traffic.sequencer_commands is not None and len(traffic.commands) >= traffic.sequencer_commands

    def _flush(self, tick: int, out: Outbox) -> None:
        """Tick `tick`'s commands (in arrival order), then its setpoints in mission order, then one ack for all."""
        traffic = self._pending.pop(tick)
        self._flushed_through = max(self._flushed_through, tick)
        t = self.clock.tick_time(tick)
        for cmd in traffic.commands:
            self._execute(cmd, t, out)
        answered = [name for name in self.drones if name in traffic.setpoints]
        for name in answered:
            self._forward(self.drones[name], traffic.setpoints[name], t, out)
        out.put(keys.RADIO_ACK, TickAck(tick=tick, source="radio", drones=tuple(answered),
                                        commands=len(traffic.commands)))

    def _flush_overdue(self) -> Outbox:
        """Safety: a tick whose traffic waited tick_wait_s of wall time goes out with what it has."""
        out = Outbox()
        now = self.clock.wall()
        for tick in sorted(self._pending):
            wait_s = self.config.tick_wait_s + (self.config.start_wait_s if tick == 0 else 0.0)
            if now - self._pending[tick].first_wall >= wait_s:
                traffic = self._pending[tick]
                drones = sorted(self._expected - set(traffic.setpoints)) if tick == self._open_tick else []
                sequencer = tick == self._open_tick and self._wait_for_sequencer and traffic.sequencer_commands is None
                missing = (", ".join(drones + (["the sequencer"] if sequencer else []))
                           or "the sim's tick or the sequencer's commands")
                message = f"tick {tick}: the radio sends its traffic without {missing} after {wait_s:.1f} s"
                log.warning("%s", message)
                # what comes later goes on air out of the tick's canonical order: the run no longer repeats itself
                out.put(keys.EVENTS, Event(kind="tick_timeout", stamp_s=self.clock.tick_time(tick), source="radio",
                                           message=message, data={"tick": tick, "waited_s": wait_s, "drones": drones,
                                                                  "sequencer": sequencer}))
                self._flush(tick, out)
        return out

    # -- on air -------------------------------------------------------------------------------------
    def _forward(self, drone: _Drone, sp: Setpoint, t: float, out: Outbox) -> None:
        """One setpoint as a full-state setpoint on the drone's link at time t, if its gate allows."""
        allowed, why = drone.gate.allows(t)
        if not allowed:
            drone.window.suppressed += 1
            log.debug("%s: setpoint held back: %s", drone.name, why)
            return
        held = self._fence(drone, sp, t, out)
        try:
            packet = FullStateSetpoint(held.position, held.velocity, held.acceleration,
                                       _yaw_quaternion(sp.yaw), 0.0, 0.0, 0.0).encode()
        except ValueError as exc:
            # beyond what the full-state setpoint's int16 fields hold (|p| > 32.767 m, a large outdoor-sized
            # arena): the position setpoint carries floats but no feedforward, so the feedforward rides in its
            # position, else the drone lags its plan by kd / kp * v (0.75 m at 1 m/s)
            self._warn_once(f"encode-{drone.name}", "%s: %s; sending position setpoints instead", drone.name, exc)
            lead = self.config.fallback_lead.position(held.position, held.velocity, held.acceleration)
            packet = PositionSetpoint(*self.geofence.hold(lead).position,
                                      yaw_deg=math.degrees(sp.yaw)).encode()
        relayed = self._unicast(drone, packet, t, out)
        if relayed is None:
            return  # the link refused it (the radio's budget, cflib's queue full): not at the drone, not timed
        drone.window.setpoints += 1
        drone.gate.forwarded(t)
        arrivals = [air.arrival for air in relayed] if self.medium is not None else [t]
        # realtime: the worker read the states at Unix time stamp_s, which is since_read_ms before now
        since_read_ms = None if sp.planning_ms is None else 1000.0 * (self._unix() - sp.stamp_s)
        for arrival in arrivals:
            ms = 1000.0 * (arrival - sp.frame_stamp_s)
            if not _a_latency(ms):
                # its frame stamp is on another clock (a publisher that is not this mission's worker): flown,
                # but not a latency; counted, it would end in statistics no payload can carry
                self._warn_once(f"stamp-{drone.name}", "%s: a setpoint's frame_stamp_s %.6g s is %.3g s from the "
                                "radio's clock: its latency is not counted", drone.name, sp.frame_stamp_s, ms / 1000)
                continue
            drone.window.frame_latency.add(ms)
            self.run_frame_latency.add(ms)
            if since_read_ms is not None:
                tracking = 1000.0 * (t - sp.frame_stamp_s) - since_read_ms
                stages = (tracking, sp.planning_ms, ms - tracking - sp.planning_ms)
                if all(map(_a_latency, stages)):
                    self.run_stages.add(*stages, sp.planning_cpu_ms)

    def _fence(self, drone: _Drone, sp: Setpoint, t: float, out: Outbox) -> Fenced:
        """The setpoint held inside the arena; a geofence event when the drone's setpoints first leave it."""
        held = self.geofence.hold(sp.position, sp.velocity, sp.acceleration)
        if held.outside_m > 0:
            drone.window.fenced += 1
            if not drone.outside:
                message = f"{drone.name}: setpoint {held.outside_m:.2f} m outside the arena, held at its edge"
                log.warning("%s", message)
                out.put(keys.EVENTS, Event(kind="geofence", stamp_s=t, source="radio", drone=drone.name,
                                           message=message, data={"drone": drone.name,
                                                                  "outside_m": round(held.outside_m, 3)}))
        drone.outside = held.outside_m > 0
        return held

    def _execute(self, cmd: RadioCommand, t: float, out: Outbox) -> None:
        """A high-level command on air at time t: broadcast for every drone, else unicast to each named one."""
        unknown = [d for d in cmd.drones if d not in self.drones]
        if unknown:
            self.bad += 1
            log.error("radio/cmd %s names drones this mission does not fly: %s", cmd.action, ", ".join(unknown))
        targets = [self.drones[d] for d in cmd.drones if d in self.drones] if cmd.drones else list(self.drones.values())
        try:
            packets, duration = self._command_packets(cmd, targets)
        except InputError as exc:
            self.bad += 1
            log.error("radio/cmd refused: %s", exc)
            return
        refused = set()
        for packet in packets:
            if cmd.drones:
                refused.update(d.name for d in targets if self._unicast(d, packet, t, out) is None)
            else:
                self._broadcast(packet, t, out, self.config.broadcast_repeats)
        if refused:  # a link that no longer takes packets (cflib's queue full): the command may not reach them
            log.error("%s: the link of %s refused it", cmd.action, ", ".join(sorted(refused)))
        for drone in targets:
            if cmd.action == "takeoff":
                drone.gate.takeoff(t, duration)
            elif cmd.action == "go_to":
                drone.gate.go_to(t, duration)
            else:
                drone.gate.ground()
        log.info("%s %s at t=%.3f s", cmd.action, ", ".join(d.name for d in targets) if cmd.drones else "(all)", t)
        if cmd.action == "emergency":
            out.put(keys.EVENTS, Event(kind="emergency", stamp_s=t, source="radio",
                                       message=f"emergency stop sent to {', '.join(d.name for d in targets)}",
                                       data={"drones": [d.name for d in targets]}))

    def _command_packets(self, cmd: RadioCommand, targets: list[_Drone]) -> tuple[list[CrtpPacket], float]:
        """The packets of a command and the duration of its manoeuvre (s)."""
        m = self.mission
        release = NotifySetpointsStop(0).encode()  # a high-level command must take over from streaming at once
        if cmd.action == "takeoff":
            # x, y at the fence's corner, inside it: only the height is checked ((0, 0) need not be in the arena)
            low_x, low_y, _ = self.geofence.low
            height = self._fenced_goal("takeoff height", (low_x, low_y, m.takeoff.height if cmd.height is None
                                                          else cmd.height))[2]
            duration = m.takeoff.duration_s if cmd.duration_s is None else cmd.duration_s
            return [Takeoff(height, duration).encode()], duration
        if cmd.action == "land":
            height = m.arena.floor if cmd.height is None else cmd.height
            duration = m.takeoff.duration_s if cmd.duration_s is None else cmd.duration_s
            return [release, Land(height, duration).encode()], duration
        if cmd.action == "go_to":
            if not cmd.drones or cmd.position is None:
                raise InputError("go_to needs named drones and a position (one goal for every drone would collide)",
                                 where="radio/cmd")
            x, y, z = self._fenced_goal("go_to goal", tuple(float(v) for v in cmd.position))
            duration = cmd.duration_s if cmd.duration_s is not None else self._go_to_duration(targets, (x, y, z))
            return [release, GoTo(x, y, z, cmd.yaw or 0.0, duration).encode()], duration
        if cmd.action == "stop":
            return [release, HighLevelStop().encode()], 0.0
        return [EmergencyStop("supervisor").encode(), EmergencyStop("localization").encode()], 0.0

    def _fenced_goal(self, what: str, goal: Vec3) -> Vec3:
        """A high-level command's goal held inside the arena, as streamed setpoints are (logged when it was not)."""
        held = self.geofence.hold(goal)
        if held.outside_m > 0:
            log.warning("%s %s is %.2f m outside the arena: held at its edge, %s", what,
                        [round(v, 3) for v in goal], held.outside_m, [round(v, 3) for v in held.position])
        return held.position

    def _go_to_duration(self, targets: list[_Drone], goal: tuple[float, float, float]) -> float:
        far = max((math.dist(self._poses[d.name][0], goal) for d in targets if d.name in self._poses), default=None)
        return self.mission.takeoff.duration_s if far is None else max(far / GO_TO_SPEED, 1.0)

    def on_frame(self, frame: MocapFrame) -> Outbox:
        """Keep the latest poses; forward them as packed external poses at pose_hz of mocap time."""
        out = Outbox()
        if not self.clock.on_frame(frame.timestamp):
            self._clock_leap("mocap frame", frame.timestamp)
        for body in frame.bodies:
            if body.name in self.drones and not body.occluded:
                self._poses[body.name] = (body.position, body.quaternion)  # type: ignore[assignment]
        self._latest_frame = frame
        if not self.config.lockstep and self.config.pose_hz > 0 and self._pose_due(frame.timestamp):
            self._send_poses(frame, frame.timestamp, out)
        out.extend(self._watchdogs(self.clock.now()))
        return out

    def _pose_due(self, t: float) -> bool:
        if self._next_pose_t is not None and t < self._next_pose_t - 1e-9:
            return False
        period = 1.0 / self.config.pose_hz
        following = (t if self._next_pose_t is None else self._next_pose_t) + period
        self._next_pose_t = following if following > t + 1e-9 else t + period  # after a gap: restart from now
        return True

    def _send_poses(self, frame: MocapFrame, t: float, out: Outbox) -> None:
        for radio in self.radios.values():
            poses = []
            for name in radio.drones:
                body = frame.body(name)
                if body is None or body.occluded:
                    continue
                pose = PackedPose(self.drones[name].radio.drone_id, body.position, body.quaternion)  # type: ignore[arg-type]
                try:
                    pose_packets = pack_poses([pose])[0].encode()  # check the pose fits int16 mm before batching it
                except ValueError as exc:
                    # out of the packed pose's int16 millimetres: the drone's own float pose instead
                    self._warn_once(f"pose-{name}", "%s: %s; forwarding its pose unpacked", name, exc)
                    self._unicast(self.drones[name], ExternalPose(*body.position, *body.quaternion).encode(), t, out)
                    continue
                if radio.broadcast is None:
                    self._unicast(self.drones[name], pose_packets, t, out)
                else:
                    poses.append(pose)
            for packed in pack_poses(poses):
                self._send(radio.broadcast, packed.encode(), t, radio, out)  # type: ignore[arg-type]

    def _watchdogs(self, t: float) -> Outbox:
        self._watched_t = t
        out = Outbox()
        for drone in self.drones.values():
            if drone.gate.watchdog_due(t):
                out.put(keys.EVENTS, Event(
                    kind="watchdog", stamp_s=t, source="radio", drone=drone.name,
                    message=f"{drone.name}: no setpoint for {self.config.watchdog_s:.2f} s: its commander watchdog "
                            "takes over (a Crazyflie levels out, then stops its motors at 2 s; the sim holds it, "
                            "then lands it)", data={"last_setpoint_s": drone.gate.last_setpoint_t}))
            if drone.gate.land_due(t):
                silent_s = t - drone.gate.last_setpoint_t  # type: ignore[operator]  # land_due: it streamed
                land = RadioCommand(action="land", drones=(drone.name,), stamp_s=t, height=self.mission.arena.floor,
                                    duration_s=self._land_duration(drone))
                self._execute(land, t, out)
                drone.gate.hold_down()
                out.put(keys.EVENTS, Event(
                    kind="land", stamp_s=t, source="radio", drone=drone.name,
                    message=f"{drone.name}: no setpoint for {silent_s:.2f} s: the radio manager lands it "
                            "(drivers.radio.land_after_silence_s)", data={"silent_s": silent_s}))
        return out

    def _land_duration(self, drone: _Drone) -> float:
        """A land from the drone's last mocap height (the takeoff's height before any pose)."""
        height = self._poses[drone.name][0][2] if drone.name in self._poses else self.mission.takeoff.height
        return land_duration_s(height - self.mission.arena.floor)

    # -- statistics ---------------------------------------------------------------------------------
    def poll(self, dropped_payloads: int = 0) -> Outbox:
        """The process's idle turn: `dropped_payloads` (its subscribers' count) for the next radio/stats; in
        lockstep, ticks overdue by tick_wait_s; in realtime, radio/stats when stats_period_s has passed, and the
        watchdogs."""
        self._dropped_payloads = dropped_payloads
        if self.config.lockstep:
            return self._flush_overdue()  # lockstep windows close on the tick grid (on_tick)
        now = self.clock.now()
        out = self._stats_due(now)
        if now - self._watched_t >= IDLE_WATCH_S:  # no frame came for a while (a mocap bridge stopped with a planner)
            out.extend(self._watchdogs(now))
        return out

    def _stats_due(self, t: float) -> Outbox:
        """radio/stats for every radio when stats_period_s of the clock has passed since the last ones."""
        out = Outbox()
        if self._last_stats_t is None:
            self._last_stats_t = t
            return out
        window = t - self._last_stats_t
        if window < self.config.stats_period_s - 1e-9:
            return out
        for stats in self.stats(t, window, self._dropped_payloads + self.bad):
            out.put(keys.RADIO_STATS, stats)
            for link in stats.links:
                self._link_errors(link, t, out)
        self._last_stats_t = t
        return out

    def _link_errors(self, link: LinkStats, t: float, out: Outbox) -> None:
        """A link_error event when the drone's link reported errors (its driver counts them), at most one every
        LINK_ERROR_EVERY_S with the errors since the last."""
        drone = self.drones[link.drone]
        if link.errors > drone.errors_told and (drone.errors_told_t is None
                                                or t - drone.errors_told_t >= LINK_ERROR_EVERY_S):
            new = link.errors - drone.errors_told
            drone.errors_told, drone.errors_told_t = link.errors, t
            out.put(keys.EVENTS, Event(kind="link_error", stamp_s=t, source="radio", drone=link.drone,
                                       message=f"{link.drone}: {new} link error(s) ({link.errors} in all), the last: "
                                               f"{link.last_error}", data={"errors": link.errors, "new": new}))

    def stats(self, t: float, window_s: float, dropped_payloads: int) -> list[RadioStats]:
        """One RadioStats per radio over the last window; resets the window counters."""
        run_p50, run_p95 = self.run_frame_latency.percentiles()
        run_stages = self.run_stages.stages()
        result = []
        for radio in self.radios.values():
            links, frame_latency = [], LatencySamples()
            for name in radio.drones:
                drone = self.drones[name]
                w = drone.window
                observed = self.medium is not None
                acked = w.delivered if observed else None
                mean, worst = w.latency.mean_max()
                p50, p95 = w.frame_latency.percentiles()
                health = drone.link.stats()
                links.append(LinkStats(drone=name, uri=drone.uri, sent=w.sent, acked=acked,
                                       ack_rate=(acked / w.sent) if observed and w.sent else None,
                                       latency_ms_mean=mean, latency_ms_max=worst, setpoints=w.setpoints,
                                       suppressed=w.suppressed, fenced=w.fenced, frame_latency_ms_p50=p50,
                                       frame_latency_ms_p95=p95, refused=w.refused, errors=health.errors,
                                       last_error=_first_line(health.last_error)))
                frame_latency.extend(w.frame_latency)
                drone.window = _Window()
            pps = radio.packets / window_s if window_s > 0 else 0.0
            p50, p95 = frame_latency.percentiles()
            result.append(RadioStats(radio=radio.key, stamp_s=t, window_s=window_s, packets_per_s=pps,
                                     budget_used=pps / radio.budget_pps if radio.budget_pps else 0.0, links=links,
                                     frame_latency_ms_p50=p50, frame_latency_ms_p95=p95,
                                     run_frame_latency_ms_p50=run_p50, run_frame_latency_ms_p95=run_p95,
                                     run_stages=run_stages, dropped_payloads=dropped_payloads))
            radio.packets = 0
        return result
