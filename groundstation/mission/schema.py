"""The mission file, as typed records: every section, field, type, default and meaning.

docs/missions.md is the reference a person reads; its field tables are
printed from these records by `python -m groundstation.mission.reference`,
so the two cannot drift apart. Lengths are metres, times seconds, rates Hz;
names that carry a unit say it (latency_ms, rate_hz, after_s).

Checks that span fields (unique URIs, separation, arena fit, known names in
events, ...) are in groundstation.mission.checks.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, Literal, Union

from drivers.uri import RadioUri, parse_radio_uri
from groundstation.bus.keys import DEFAULT_GROUP, NAME_PATTERN
from groundstation.mission.declarative import spec

Vec2 = tuple[float, float]
Vec3 = tuple[float, float, float]
Vec4 = tuple[float, float, float, float]

NAME_HINT = "a name: a letter followed by letters, digits, '_' or '-'"
# Stricter than cflib (drivers.uri): a mission names channel, datarate and the full address of every drone.
URI_PATTERN = r"radio://[0-9]{1,2}/[0-9]{1,3}/(250K|1M|2M)/[0-9A-Fa-f]{10}"
URI_HINT = "a Crazyflie radio URI like radio://0/80/2M/E7E7E7E701 (dongle/channel/datarate/10 hex digits)"
PHASE_NAME_PATTERN = r"[A-Za-z0-9][A-Za-z0-9_ .+-]{0,39}"


# --- arena and clock ----------------------------------------------------------------------------

@dataclass(frozen=True, kw_only=True)
class Arena:
    size: Vec2 | None = spec(None, gt=0, doc="[width along x, depth along y], m, centred on the origin (give size or bounds)")
    bounds: Vec4 | None = spec(None, doc="[xmin, ymin, xmax, ymax], m (give size or bounds)")
    floor: float = spec(0.0, doc="height of the floor, m: drones start at or above it")
    ceiling: float = spec(2.5, gt=0, doc="highest height a drone may reach, m")

    @property
    def box(self) -> Vec4:
        """(xmin, ymin, xmax, ymax), m, whichever of size and bounds was given."""
        if self.bounds is not None:
            return self.bounds
        assert self.size is not None, "checks.check_arena guarantees size or bounds"
        w, d = self.size
        return (-w / 2, -d / 2, w / 2, d / 2)


@dataclass(frozen=True, kw_only=True)
class Clock:
    mode: Literal["lockstep", "realtime"] = spec(
        "lockstep", doc="lockstep: the sim advances a tick only when every living worker answered (tests, benchmarks); "
                        "realtime: wall clock (demos, hardware)")
    planner_hz: float = spec(10.0, ge=0.1, le=1000, doc="planning rate; one lockstep tick is 1 / planner_hz s")
    physics_hz: float = spec(480.0, gt=0, le=10000, doc="sim physics rate (at least planner_hz; at 1e9 Hz a tick "
                                                         "took the sim a third of an hour)")
    tick_timeout_s: float = spec(10.0, gt=0, doc="lockstep: wall-clock time the sim waits for a tick's answers "
                                                  "before it reports who is missing (log, tick_timeout event, the "
                                                  "summary's tick_timeouts) and goes on")
    start_timeout_s: float = spec(60.0, gt=0, doc="lockstep: wall-clock time the sequencer holds the first tick for "
                                                   "the takeoff (the workers' start-up); the sim and the radio manager "
                                                   "wait this much longer for tick 0 than for the others")

    @property
    def dt_s(self) -> float:
        """The planner's (and a lockstep tick's) time step, s."""
        return 1.0 / self.planner_hz


# --- drivers ------------------------------------------------------------------------------------

@dataclass(frozen=True, kw_only=True)
class RadioLink:
    id: int = spec(ge=0, le=15, doc="dongle index: the 0 in radio://0/80/2M/...")
    channel: int = spec(80, ge=0, le=125, doc="radio channel the dongle listens on")
    datarate: Literal["250K", "1M", "2M"] = spec("2M", doc="air data rate")
    loss: float = spec(0.0, ge=0, lt=1, doc="mock radio: probability that a packet is lost")
    latency_ms: float = spec(2.0, ge=0, doc="mock radio: one-way latency, ms")
    jitter_ms: float = spec(0.5, ge=0, doc="mock radio: standard deviation of the latency, ms")
    packets_per_s: float = spec(1000.0, gt=0, doc="mock radio: packet budget of the dongle (unicast + broadcast)")


FIRMWARE_STOP_S = 2.0  # a Crazyflie's commander watchdog stops its motors this long after its last setpoint


@dataclass(frozen=True, kw_only=True)
class Radio:
    driver: Literal["mock", "cflib"] = spec("mock", doc="mock: the emulated Crazyradio; cflib: the real one "
                                                        "(or cflib's udp driver against the sim)")
    radios: tuple[RadioLink, ...] | None = spec(
        None, min_items=1, doc="the dongles; every robot's URI must name one of them with its channel and datarate. "
                               "Default: one dongle per index the URIs use, with the default link settings")
    land_after_silence_s: float | None = spec(
        None, ge=0, lt=FIRMWARE_STOP_S,
        doc="a drone that was streaming and has had no setpoint for this long (its planner died, or stalled) is sent "
            "a high-level land by the radio manager, before a real Crazyflie's watchdog stops its motors at 2 s; 0: "
            "never. Default: 1.0 with cflib, 0 with the mock radio (the sim's watchdog lands it)")


@dataclass(frozen=True, kw_only=True)
class Mocap:
    source: Literal["sim", "external"] = spec("sim", doc="sim: the sim's emitter; external: a motion-capture bridge")
    rate_hz: float = spec(120.0, gt=0, le=2000, doc="frame rate (Crazyswarm2 warns outside 80..120 Hz)")
    noise_std_m: float = spec(0.001, ge=0, doc="sim: standard deviation of the position noise, m")
    dropout: float = spec(0.0, ge=0, lt=1, doc="sim: probability that a body is missing from a frame")


@dataclass(frozen=True, kw_only=True)
class Drivers:
    sim: bool = spec(True, doc="true: sim_backend stands in for the drones and the room")
    radio: Radio = spec(default_factory=Radio, doc="the radio link to the drones")
    mocap: Mocap = spec(default_factory=Mocap, doc="motion capture")
    udp_base_port: int = spec(19850, ge=1024, le=65535, doc="sim with cflib: drone i (0-based, mission order) "
                                                            "serves CRTP over udp://127.0.0.1:udp_base_port+i")


# --- robots and groups --------------------------------------------------------------------------

@dataclass(frozen=True, kw_only=True)
class Battery:
    voltage_warning: float = spec(3.8, gt=0, doc="warn the operator below this voltage, V")
    voltage_critical: float = spec(3.7, gt=0, doc="land below this voltage, V")


# the planner's motion model (planner.dynamics.model) of each kind of vehicle
VEHICLE_DYNAMICS: dict[str, str] = {"quadrotor": "double_integrator", "fixed_wing": "unicycle"}


@dataclass(frozen=True, kw_only=True)
class RobotType:
    radius: float = spec(0.2, gt=0, doc="collision radius, m: two drones collide closer than the sum of their radii")
    vehicle: Literal["quadrotor", "fixed_wing"] = spec(
        "quadrotor", doc="what flies: quadrotor (planned as a double integrator) or fixed_wing (a unicycle that cannot "
                         "hover); it picks planner.dynamics.model")
    battery: Battery = spec(default_factory=Battery, doc="battery thresholds (Crazyswarm2 robot_types style)")


BUILTIN_ROBOT_TYPES: dict[str, RobotType] = {"cf21": RobotType()}


@dataclass(frozen=True, kw_only=True)
class Robot:
    name: str = spec(doc="the key under robots", from_key=True)
    uri: str = spec(pattern=URI_PATTERN, pattern_hint=URI_HINT, doc="radio://<dongle>/<channel>/<datarate>/<address>")
    initial_position: Vec3 = spec(doc="[x, y, z] where it stands at the start, m")
    enabled: bool = spec(True, doc="false: left out of the mission (Crazyswarm2 style)")
    type: str = spec("cf21", doc="a robot type: built-in cf21 or one under robot_types")
    group: str = spec(DEFAULT_GROUP, pattern=NAME_PATTERN, pattern_hint=NAME_HINT,
                      doc="drones of one group share plans; other groups see them only through motion capture")

    @property
    def radio_uri(self) -> RadioUri:
        """The URI parsed by the radio drivers' own parser (drivers.uri), address as an int."""
        return parse_radio_uri(self.uri, where=f"robots.{self.name}.uri")


@dataclass(frozen=True, kw_only=True)
class Group:
    name: str = spec(doc="the key under groups", from_key=True)
    description: str = spec("", doc="what the group is for")
    share_plans: bool = spec(True, doc="false: members do not read each other's plans either (each drone sees "
                                       "the others only through motion capture)")


# --- flight ------------------------------------------------------------------------------------

@dataclass(frozen=True, kw_only=True)
class Takeoff:
    height: float = spec(1.0, gt=0, doc="height to take off to, m (within floor..ceiling)")
    duration_s: float = spec(2.5, gt=0, doc="time the high-level takeoff takes, s")


@dataclass(frozen=True, kw_only=True)
class Prediction:
    neighbours: dict[str, Any] = spec(default_factory=dict, shown_as="a mapping", doc="the roll-forward of the "
                                      "neighbours' shared plans, handed to "
                                      "groundstation.prediction.NeighbourPredictionConfig.from_mapping")


@dataclass(frozen=True, kw_only=True)
class WorkerPolicy:
    on_death: Literal["land", "redispatch"] = spec(
        "land", doc="when a worker dies: land its drones, or hand them to another living worker")
    lease_ms: int = spec(1000, ge=100, doc="zenoh link lease of workers: a frozen worker is noticed after about this")


# --- phases -------------------------------------------------------------------------------------

@dataclass(frozen=True, kw_only=True)
class ConvergedTrigger:
    type: Literal["converged"] = spec(doc="ends when coverage has stayed at or above `coverage` for hold_s")
    coverage: float = spec(0.9, gt=0, le=1, doc="coverage threshold (a fraction)")
    hold_s: float = spec(2.0, ge=0, doc="how long coverage must stay at or above the threshold, s")


@dataclass(frozen=True, kw_only=True)
class TimeoutTrigger:
    type: Literal["timeout"] = spec(doc="ends after_s after the phase started")
    after_s: float = spec(gt=0, doc="phase duration, s")


@dataclass(frozen=True, kw_only=True)
class WaypointTrigger:
    type: Literal["waypoint"] = spec(doc="ends when the moving pattern reaches the end of its path")


@dataclass(frozen=True, kw_only=True)
class OperatorTrigger:
    type: Literal["operator"] = spec(doc="ends when the operator runs `gs advance`")


Trigger = Union[ConvergedTrigger, TimeoutTrigger, WaypointTrigger, OperatorTrigger]


@dataclass(frozen=True, kw_only=True)
class GroupPhase:
    name: str = spec(doc="the group's name (the key)", from_key=True)
    pattern: Any = spec(None, shown_as="a shape name or a mapping", doc="this group's pattern instead of the phase's")
    centre: Vec2 | None = spec(None, doc="this group's centre instead of the phase's, m")
    path: tuple[Vec2, ...] | None = spec(None, min_items=2, doc="this group's path instead of the phase's, m")
    speed: float | None = spec(None, gt=0, doc="this group's speed along its path, m/s")


@dataclass(frozen=True, kw_only=True)
class Phase:
    name: str = spec(pattern=PHASE_NAME_PATTERN, pattern_hint="a short name (letters, digits, space, _ . + -)",
                     doc="what status, events and the summary call it")
    pattern: Any = spec(shown_as="a shape name or a mapping",
                        doc="the pattern description, handed to groundstation.patterns.build_pattern (see Patterns)")
    centre: Vec2 | None = spec(None, doc="where the pattern sits, m (an offset; default: where its description puts it)")
    path: tuple[Vec2, ...] | None = spec(None, min_items=2, doc="a moving pattern's centre follows these points, m")
    speed: float | None = spec(None, gt=0, doc="speed of the centre along path, m/s (required with path)")
    trigger: Trigger = spec(default_factory=lambda: ConvergedTrigger(type="converged"), doc="when the phase ends")
    timeout_s: float | None = spec(None, gt=0, doc="safety cap: the phase ends after this whatever the trigger, s")
    groups: dict[str, GroupPhase] = spec(default_factory=dict, pattern=NAME_PATTERN, pattern_hint=NAME_HINT,
                                         doc="per-group changes to pattern, centre, path, speed")
    planner: dict[str, Any] = spec(default_factory=dict, shown_as="a mapping",
                                   doc="energy gains for this phase only (sections boundary, attraction, repulsion, "
                                       "control_effort, velocity), merged field by field over the mission's planner")

    def for_group(self, group: str) -> GroupPhase:
        """What `group` forms in this phase: its own pattern / placement / speed where given, else the phase's.

        A group that gives its own centre or path replaces both of the phase's.
        """
        own = self.groups.get(group)
        if own is None:
            return GroupPhase(name=group, pattern=self.pattern, centre=self.centre, path=self.path, speed=self.speed)
        placed = own.centre is not None or own.path is not None
        return GroupPhase(name=group,
                          pattern=self.pattern if own.pattern is None else own.pattern,
                          centre=own.centre if placed else self.centre,
                          path=own.path if placed else self.path,
                          speed=self.speed if own.speed is None else own.speed)


# --- events and obstacles -----------------------------------------------------------------------

@dataclass(frozen=True, kw_only=True)
class KillEvent:
    at_s: float = spec(ge=0, doc="when, s after the first phase started")
    kill: tuple[str, ...] = spec(min_items=1, doc="names of the drones to remove")
    mode: Literal["land", "crash"] = spec("land", doc="land: they land; crash: their workers are killed (SIGKILL)")


@dataclass(frozen=True, kw_only=True)
class StaticObstacle:
    centre: Vec2 = spec(doc="[x, y], m")
    radius: float = spec(gt=0, doc="m (a vertical cylinder)")
    name: str | None = spec(None, doc="a label for the dashboard")


@dataclass(frozen=True, kw_only=True)
class DynamicObstacle:
    centre: Vec2 = spec(doc="middle of its motion, [x, y], m")
    radius: float = spec(gt=0, doc="m")
    amplitude: float = spec(ge=0, doc="it moves centre + amplitude sin(omega t + phase) direction, m")
    direction: Vec2 = spec((1.0, 0.0), doc="direction of the motion (normalised)")
    speed: float | None = spec(None, gt=0, doc="peak speed, m/s (omega = speed / amplitude); give speed or omega")
    omega: float | None = spec(None, gt=0, doc="angular frequency, rad/s; give speed or omega")
    phase: float = spec(0.0, doc="phase at t = 0, rad")
    name: str | None = spec(None, doc="a label for the dashboard")

    @property
    def angular_frequency(self) -> float:
        """omega, rad/s, whichever of speed and omega was given (checks guarantee one)."""
        if self.omega is not None:
            return self.omega
        assert self.speed is not None and self.amplitude > 0, "checks.check_obstacles guarantees speed or omega"
        return self.speed / self.amplitude


@dataclass(frozen=True, kw_only=True)
class Obstacles:
    static: tuple[StaticObstacle, ...] = spec((), doc="obstacles that stand still (circles)")
    dynamic: tuple[DynamicObstacle, ...] = spec((), doc="obstacles moving sinusoidally; planners see them only "
                                                       "through motion capture tracks")


# --- the mission --------------------------------------------------------------------------------

@dataclass(frozen=True, kw_only=True)
class Mission:
    name: str = spec(pattern=NAME_PATTERN, pattern_hint=NAME_HINT, doc="the mission's name (status, summary)")
    description: str = spec("", doc="what it shows, for people")
    arena: Arena = spec(doc="the flight volume")
    clock: Clock = spec(default_factory=Clock, doc="time")
    drivers: Drivers = spec(default_factory=Drivers, doc="what stands behind the bus: sim or hardware")
    robots: dict[str, Robot] = spec(min_items=1, pattern=NAME_PATTERN, pattern_hint=NAME_HINT,
                                    doc="the drones, name -> settings (Crazyswarm2 robots: style), in mission order")
    robot_types: dict[str, RobotType] = spec(default_factory=dict, pattern=NAME_PATTERN, pattern_hint=NAME_HINT,
                                             doc="robot types besides the built-in cf21")
    groups: dict[str, Group] = spec(default_factory=dict, pattern=NAME_PATTERN, pattern_hint=NAME_HINT,
                                    doc="the groups robots name; default: one group per name used, sharing plans")
    planner: dict[str, Any] = spec(default_factory=dict, shown_as="a mapping", doc="planner settings, handed to "
                                                             "groundstation.planner.PlannerConfig.from_mapping")
    prediction: Prediction = spec(default_factory=Prediction, doc="how a planner predicts its neighbours")
    area_per_agent: float = spec(0.6, gt=0, doc="m^2 of pattern per drone when a pattern gives neither size nor area")
    takeoff: Takeoff = spec(default_factory=Takeoff, doc="takeoff before the first phase")
    workers: WorkerPolicy = spec(default_factory=WorkerPolicy, doc="planner workers")
    phases: tuple[Phase, ...] = spec(min_items=1, doc="what the swarm does, in order")
    events: tuple[KillEvent, ...] = spec((), doc="scheduled events")
    obstacles: Obstacles = spec(default_factory=Obstacles, doc="obstacles in the arena")
    source: str = spec("<text>", internal=True, doc="the file it was read from")

    @property
    def drones(self) -> tuple[Robot, ...]:
        """The enabled robots, in mission order (this order numbers UDP ports and dispatch)."""
        return tuple(r for r in self.robots.values() if r.enabled)

    @property
    def drone_names(self) -> tuple[str, ...]:
        return tuple(r.name for r in self.drones)

    def robot_type(self, robot: Robot) -> RobotType:
        return {**BUILTIN_ROBOT_TYPES, **self.robot_types}[robot.type]

    def group_members(self, group: str) -> tuple[str, ...]:
        """Names of the enabled drones of `group`, in mission order."""
        return tuple(r.name for r in self.drones if r.group == group)

    @property
    def group_names(self) -> tuple[str, ...]:
        """Groups with at least one enabled drone, in order of first appearance."""
        return tuple(dict.fromkeys(r.group for r in self.drones))

    def group(self, name: str) -> Group:
        """The group's settings (declared under groups, or the defaults)."""
        return self.groups.get(name) or Group(name=name)

    def udp_port(self, drone: str) -> int:
        """CRTP-over-UDP port of an enabled drone: udp_base_port + its index in mission order."""
        return self.drivers.udp_base_port + self.drone_names.index(drone)
