"""A virtual Crazyflie: decodes the CRTP packets it receives and behaves as the firmware does where it matters.

- Idle on the floor, motors off, until a high-level takeoff or a low-level setpoint.
- High-level takeoff / land / go_to run smooth 7th-order trajectories
  (`sim_backend.trajectory`); a land to the floor ends with the motors off.
- Low-level setpoints (full-state, position, velocity-world) have priority over
  the high-level commander until notify-setpoints-stop; then (once the last
  setpoint's remain-valid time is over, or at once when a high-level command
  follows) the high-level commander hovers where the drone is and takes
  go_to / land again.
- Commander watchdog on low-level setpoints: none for 0.5 s -> hold position;
  none for 2 s -> land and disarm (the firmware levels out at 0.5 s and cuts
  the motors at 2 s; holding and landing is the behaviour the brief asks of
  the sim and is what a safe operator expects).
- STOP setpoint, high-level stop, emergency stop and crashes cut the motors:
  the drone falls under gravity to the floor. An emergency stop also locks it
  until `reboot()` (the firmware's supervisor lock).
- External position / pose (and the packed pose: the item whose id is the last
  byte of the radio address) is kept as `estimate`; other ids go to `peers`
  (peer localization). The controller tracks the simulated true state: the sim
  stands in for an estimator that has converged on the motion capture.
- Battery: 4.2 V full, falling linearly with motors-on time to the critical
  3.7 V after `flight_endurance_s`; states ok / warning (<= 3.8 V) / critical
  (<= 3.7 V), Crazyswarm2's thresholds.
- A packet that does not decode, or carries a non-finite value or a non-positive
  duration, is rejected: counted by kind in `rejected`, its reason kept in
  `rejections`. A valid command that does not apply now (takeoff while flying,
  a high-level command while low-level setpoints rule) is counted in `ignored`.

Physics: point mass. The controller commands a = a_ref + kp (p_ref - p) + kd (v_ref - v),
bounded in norm by `max_acceleration`; the achieved acceleration follows it
with a first-order lag `response_time_s`; semi-implicit Euler integration.
Thread use: `receive` may be called from any thread (UDP); everything else
from the thread that steps the world.
"""

from __future__ import annotations

import dataclasses
import functools
import math
import queue
from collections import Counter, deque
from dataclasses import dataclass
from enum import Enum

from drivers.crtp import (
    DecodeError,
    EmergencyStop,
    ExternalPose,
    ExternalPosePacked,
    ExternalPosition,
    FullStateSetpoint,
    GoTo,
    HighLevelStop,
    Land,
    NotifySetpointsStop,
    NullPacket,
    PositionSetpoint,
    SetGroupMask,
    StopSetpoint,
    Takeoff,
    VelocityWorldSetpoint,
    decode,
)
from drivers.uri import RadioUri, parse_radio_uri
from groundstation.errors import InputError
from sim_backend.trajectory import Reference, Segment, wrap_angle

Vec3 = tuple[float, float, float]
Quat = tuple[float, float, float, float]
_ZERO: Vec3 = (0.0, 0.0, 0.0)
_LOW_LEVEL = (FullStateSetpoint, PositionSetpoint, VelocityWorldSetpoint)


@dataclass(frozen=True)
class CrazyflieConfig:
    """Flight model, watchdog, battery. Accelerations m/s^2, times s, gains 1/s^2 and 1/s, volts."""

    max_acceleration: float = 8.0
    response_time_s: float = 0.05
    position_gain: float = 6.0
    velocity_gain: float = 4.5
    yaw_response_time_s: float = 0.1
    watchdog_hold_s: float = 0.5
    watchdog_land_s: float = 2.0
    landing_speed: float = 0.4
    landed_height: float = 0.05
    battery_full_v: float = 4.2
    battery_warning_v: float = 3.8
    battery_critical_v: float = 3.7
    battery_empty_v: float = 3.0
    flight_endurance_s: float = 420.0
    floor_z: float = 0.0
    gravity: float = 9.81

    def __post_init__(self) -> None:
        for f in dataclasses.fields(self):
            value = getattr(self, f.name)
            if not isinstance(value, (int, float)) or not math.isfinite(value):
                raise InputError(f"expected a finite number, found {value!r}", where=f"crazyflie.{f.name}")
            if f.name != "floor_z" and value <= 0:
                raise InputError(f"expected a positive number, found {value!r}", where=f"crazyflie.{f.name}")
        if not self.watchdog_hold_s < self.watchdog_land_s:
            raise InputError("the hold timeout must be shorter than the land timeout", where="crazyflie.watchdog_hold_s")
        if not self.battery_full_v > self.battery_warning_v > self.battery_critical_v > self.battery_empty_v:
            raise InputError("expected full > warning > critical > empty", where="crazyflie.battery_warning_v")


class Mode(str, Enum):
    IDLE = "idle"  # on the floor, motors off
    HIGH_LEVEL = "high_level"  # following or holding a high-level trajectory
    LOW_LEVEL = "low_level"  # tracking streamed setpoints
    HOLD = "hold"  # watchdog: setpoints stopped, holding position
    FALLING = "falling"  # motors off above the floor


@dataclass(frozen=True)
class EstimatedPose:
    """The last external pose the drone received: sim time s, position m, quaternion (x, y, z, w) or None."""

    time: float
    position: Vec3
    quaternion: Quat | None


@dataclass(frozen=True)
class CrazyflieState:
    """A snapshot for status, mocap and tests."""

    name: str
    time: float
    position: Vec3
    velocity: Vec3
    yaw: float
    status: str
    motors_on: bool
    battery_voltage: float
    battery_state: str
    rejected: int
    ignored: int


def yaw_quaternion(yaw: float) -> Quat:
    """(x, y, z, w) of a rotation by yaw (rad) about z."""
    return (0.0, 0.0, math.sin(yaw / 2.0), math.cos(yaw / 2.0))


def quaternion_yaw(q: Quat) -> float:
    x, y, z, w = q
    return math.atan2(2.0 * (w * z + x * y), 1.0 - 2.0 * (y * y + z * z))


def _all_finite(message: object) -> bool:
    """Every float in a decoded packet (nested dataclasses and tuples included) is finite. Walks the fields
    in place: dataclasses.astuple deep-copies, and every drone checks every broadcast pose packet."""
    if isinstance(message, float):
        return math.isfinite(message)
    if isinstance(message, (tuple, list)):
        return all(_all_finite(v) for v in message)
    if dataclasses.is_dataclass(message):
        return all(_all_finite(getattr(message, f.name)) for f in dataclasses.fields(message))
    return True


@functools.lru_cache(maxsize=16)
def _response(dt: float, time_constant_s: float) -> float:
    """The share of a first-order lag closed in one step dt (cached: the step is fixed, the physics rate high)."""
    return 1.0 - math.exp(-dt / time_constant_s)


class VirtualCrazyflie:
    """One simulated drone. `uri` is its radio URI (the address's last byte is its id)."""

    def __init__(
        self,
        name: str,
        initial_position: Vec3,
        *,
        uri: str = "radio://0/80/2M/E7E7E7E7E7",
        yaw: float = 0.0,
        config: CrazyflieConfig | None = None,
    ) -> None:
        numbers = isinstance(initial_position, (tuple, list)) and all(
            isinstance(v, (int, float)) and not isinstance(v, bool) and math.isfinite(v) for v in initial_position
        )
        if not (numbers and len(initial_position) == 3):
            raise InputError(f"expected [x, y, z] in metres, found {initial_position!r}", where=f"{name}.initial_position")
        self.name = name
        self.radio: RadioUri = parse_radio_uri(uri, where=f"{name}.uri")
        self.config = config or CrazyflieConfig()
        self.position = [float(v) for v in initial_position]
        self.position[2] = max(self.position[2], self.config.floor_z)
        self.velocity = [0.0, 0.0, 0.0]
        self.acceleration = [0.0, 0.0, 0.0]
        self.yaw = float(yaw)
        self.time = 0.0
        self.mode = Mode.IDLE
        self.locked = False
        self.crashed = False
        self.group_mask = 0
        self.flight_time_s = 0.0
        self.estimate: EstimatedPose | None = None
        self.peers: dict[int, EstimatedPose] = {}
        self.packets_received = 0
        self.rejected: Counter[str] = Counter()
        self.rejections: deque[tuple[float, str]] = deque(maxlen=100)
        self.ignored: Counter[str] = Counter()
        self._inbox: queue.SimpleQueue[bytes] = queue.SimpleQueue()
        self._segment: Segment | None = None
        self._segment_kind = ""
        self._disarm_after_segment = False
        self._setpoint: FullStateSetpoint | PositionSetpoint | VelocityWorldSetpoint | None = None
        self._setpoint_reference: Reference | None = None  # _setpoint's while it streams (None: a velocity setpoint)
        self._last_setpoint_t = 0.0
        self._notify_stop_at: float | None = None
        self._hold: Reference | None = None
        self._yaw_ref = self.yaw

    # ------------------------------------------------------------------ radio side
    def receive(self, raw: bytes) -> None:
        """A CRTP frame (header + payload) arrives; handled at the next step. Thread-safe."""
        self._inbox.put(bytes(raw))

    # ------------------------------------------------------------------ readings
    @property
    def motors_on(self) -> bool:
        return self.mode not in (Mode.IDLE, Mode.FALLING)

    @property
    def airborne(self) -> bool:
        return self.position[2] > self.config.floor_z + 1e-6

    @property
    def quaternion(self) -> Quat:
        return yaw_quaternion(self.yaw)

    @property
    def battery_voltage(self) -> float:
        c = self.config
        drop = (c.battery_full_v - c.battery_critical_v) * self.flight_time_s / c.flight_endurance_s
        return max(c.battery_full_v - drop, c.battery_empty_v)

    @property
    def battery_state(self) -> str:
        v = self.battery_voltage
        if v <= self.config.battery_critical_v:
            return "critical"
        return "warning" if v <= self.config.battery_warning_v else "ok"

    @property
    def status(self) -> str:
        """crashed, emergency, idle, falling, streaming, hold, taking_off, landing, going_to or hovering."""
        if self.crashed:
            return "crashed"
        if self.locked:
            return "emergency"
        if self.mode is Mode.LOW_LEVEL:
            return "streaming"
        if self.mode is Mode.HIGH_LEVEL:
            finished = self._segment is None or self._segment.finished(self.time)
            return "hovering" if finished else self._segment_kind
        return self.mode.value

    def state(self) -> CrazyflieState:
        return CrazyflieState(
            self.name,
            self.time,
            tuple(self.position),  # type: ignore[arg-type]
            tuple(self.velocity),  # type: ignore[arg-type]
            self.yaw,
            self.status,
            self.motors_on,
            self.battery_voltage,
            self.battery_state,
            sum(self.rejected.values()),
            sum(self.ignored.values()),
        )

    # ------------------------------------------------------------------ world side
    def crash(self) -> None:
        """The world detected a collision: it stops where it hit, falls to the floor and ignores commands."""
        self.crashed = True
        self.velocity[0] = self.velocity[1] = 0.0
        self._cut_motors()

    def reboot(self) -> None:
        """Power cycle: motors off, the emergency lock and all commander state cleared (a crash stays)."""
        self._cut_motors()
        self.locked = False
        self.group_mask = 0
        self._setpoint = None

    def step(self, t: float, dt: float) -> None:
        """Handle the packets that arrived, run the watchdog, then integrate from t to t + dt."""
        inbox = self._inbox
        while not inbox.empty():  # one consumer: not empty means get_nowait has a packet (no exception per step)
            self._handle(inbox.get_nowait(), t)
        self._watchdog(t)
        if self.motors_on:
            reference, use_position = self._reference(t, dt)
            self._track(reference, dt, use_position)
            self.flight_time_s += dt
            if self._disarm_after_segment and self._segment is not None and self._segment.finished(t + dt):
                self._cut_motors()
        else:
            self._fall(dt)
        self.time = t + dt

    # ------------------------------------------------------------------ packets
    def _reject(self, kind: str, reason: str, t: float) -> None:
        self.rejected[kind] += 1
        self.rejections.append((t, reason))

    def _handle(self, raw: bytes, t: float) -> None:
        self.packets_received += 1
        msg = decode(raw)
        if isinstance(msg, DecodeError):
            self._reject(msg.kind, msg.reason, t)
            return
        if isinstance(msg, NullPacket):
            return
        if not _all_finite(msg):
            self._reject("value", f"{type(msg).__name__} carries a non-finite value", t)
            return
        if isinstance(msg, (Takeoff, Land, GoTo)) and not msg.duration_s > 0:
            self._reject("value", f"{type(msg).__name__}: duration must be > 0 s, found {msg.duration_s}", t)
            return
        if isinstance(msg, EmergencyStop):
            self.locked = True
            self._cut_motors()
            return
        if isinstance(msg, (ExternalPosition, ExternalPose, ExternalPosePacked)):
            self._ingest_pose(msg, t)
            return
        if self.crashed or self.locked:
            self.ignored["crashed" if self.crashed else "locked by emergency stop"] += 1
            return
        if isinstance(msg, StopSetpoint):
            self._setpoint = None
            self._cut_motors()
        elif isinstance(msg, _LOW_LEVEL):
            self._low_level(msg, t)
        elif isinstance(msg, NotifySetpointsStop):
            if self.mode in (Mode.LOW_LEVEL, Mode.HOLD):
                self._notify_stop_at = t + msg.remain_valid_ms / 1000.0
        elif isinstance(msg, SetGroupMask):
            self.group_mask = msg.group_mask
        else:
            self._high_level(msg, t)

    def _ingest_pose(self, msg: ExternalPosition | ExternalPose | ExternalPosePacked, t: float) -> None:
        if isinstance(msg, ExternalPosition):
            self.estimate = EstimatedPose(t, (msg.x, msg.y, msg.z), None)
        elif isinstance(msg, ExternalPose):
            self.estimate = EstimatedPose(t, (msg.x, msg.y, msg.z), (msg.qx, msg.qy, msg.qz, msg.qw))
        else:
            for pose in msg.poses:
                if pose.drone_id == self.radio.drone_id:
                    self.estimate = EstimatedPose(t, pose.position, pose.quaternion)
                else:
                    self.peers[pose.drone_id] = EstimatedPose(t, pose.position, None)

    def _low_level(self, msg: FullStateSetpoint | PositionSetpoint | VelocityWorldSetpoint, t: float) -> None:
        if isinstance(msg, VelocityWorldSetpoint) and not isinstance(self._setpoint, VelocityWorldSetpoint):
            self._yaw_ref = self.yaw
        self._setpoint = msg
        self._setpoint_reference = self._streamed_reference(msg)
        self._last_setpoint_t = t
        self._notify_stop_at = None
        self._segment = None
        self._disarm_after_segment = False
        self.mode = Mode.LOW_LEVEL

    def _high_level(self, msg: Takeoff | Land | GoTo | HighLevelStop, t: float) -> None:
        if msg.group_mask and not msg.group_mask & self.group_mask:
            self.ignored["not in the command's group"] += 1
            return
        if self.mode in (Mode.LOW_LEVEL, Mode.HOLD):
            if self._notify_stop_at is None:
                self.ignored["low-level setpoints have priority until notify-setpoints-stop"] += 1
                return
            # after notify-setpoints-stop the next high-level command takes over at once
            self._release_low_level(t)
        if isinstance(msg, Takeoff):
            if self.mode is not Mode.IDLE:
                self.ignored["takeoff while not landed"] += 1
                return
            start = Reference(tuple(self.position), _ZERO, _ZERO, self.yaw)  # type: ignore[arg-type]
            yaw = self.yaw if msg.use_current_yaw else msg.yaw_rad
            goal = (self.position[0], self.position[1], msg.height_m)
            self._start_segment(Segment(t, msg.duration_s, start, goal, yaw), "taking_off", disarm=False)
            return
        if self.mode is not Mode.HIGH_LEVEL:
            self.ignored[f"{type(msg).__name__} while not flying"] += 1
            return
        if isinstance(msg, HighLevelStop):
            self._cut_motors()
            return
        start = self._hl_reference(t)
        if isinstance(msg, Land):
            yaw = self.yaw if msg.use_current_yaw else msg.yaw_rad
            goal = (start.position[0], start.position[1], msg.height_m)
            disarm = msg.height_m <= self.config.floor_z + self.config.landed_height
            self._start_segment(Segment(t, msg.duration_s, start, goal, yaw), "landing", disarm=disarm)
            return
        if msg.relative:
            goal = (start.position[0] + msg.x, start.position[1] + msg.y, start.position[2] + msg.z)
            yaw = start.yaw + msg.yaw_rad
        else:
            goal, yaw = (msg.x, msg.y, msg.z), msg.yaw_rad
        self._start_segment(Segment(t, msg.duration_s, start, goal, yaw, linear=msg.linear), "going_to", disarm=False)

    # ------------------------------------------------------------------ commander
    def _start_segment(self, segment: Segment, kind: str, *, disarm: bool) -> None:
        self._segment = segment
        self._segment_kind = kind
        self._disarm_after_segment = disarm
        self.mode = Mode.HIGH_LEVEL

    def _current_state_reference(self) -> Reference:
        return Reference(tuple(self.position), tuple(self.velocity), tuple(self.acceleration), self.yaw)  # type: ignore[arg-type]

    def _hl_reference(self, t: float) -> Reference:
        return self._segment.at(t) if self._segment is not None else self._current_state_reference()

    def _release_low_level(self, t: float) -> None:
        """The high-level commander takes over where the drone is and brings it to rest there."""
        here = self._current_state_reference()
        self._setpoint = None
        self._notify_stop_at = None
        self._start_segment(Segment(t, 1.0, here, here.position, self.yaw), "hovering", disarm=False)

    def _watchdog(self, t: float) -> None:
        if self.mode not in (Mode.LOW_LEVEL, Mode.HOLD):
            return
        if self._notify_stop_at is not None and t >= self._notify_stop_at:
            self._release_low_level(t)
            return
        age = t - self._last_setpoint_t
        if self.mode is Mode.LOW_LEVEL and age >= self.config.watchdog_hold_s:
            self.mode = Mode.HOLD
            self._hold = Reference(tuple(self.position), _ZERO, _ZERO, self.yaw)  # type: ignore[arg-type]
        if self.mode is Mode.HOLD and age >= self.config.watchdog_land_s:
            self._setpoint = None
            start = self._current_state_reference()
            floor = self.config.floor_z
            duration = max((self.position[2] - floor) / self.config.landing_speed, 0.5)
            goal = (self.position[0], self.position[1], floor)
            self._start_segment(Segment(t, duration, start, goal, self.yaw), "landing", disarm=True)

    def _reference(self, t: float, dt: float) -> tuple[Reference, bool]:
        """(reference, whether the position term is active)."""
        if self.mode is Mode.HIGH_LEVEL:
            return self._hl_reference(t), True
        if self.mode is Mode.HOLD and self._hold is not None:
            return self._hold, True
        if self._setpoint_reference is not None:
            return self._setpoint_reference, True
        sp = self._setpoint
        assert isinstance(sp, VelocityWorldSetpoint)
        self._yaw_ref = wrap_angle(self._yaw_ref + math.radians(sp.yaw_rate_deg_s) * dt)
        return Reference(tuple(self.position), (sp.vx, sp.vy, sp.vz), _ZERO, self._yaw_ref), False  # type: ignore[arg-type]

    @staticmethod
    def _streamed_reference(sp: FullStateSetpoint | PositionSetpoint | VelocityWorldSetpoint) -> Reference | None:
        """The fixed reference of a position or full-state setpoint, built once when it arrives rather than at each
        of the physics steps it is tracked for; None for a velocity setpoint (its reference moves with the drone)."""
        if isinstance(sp, PositionSetpoint):
            return Reference((sp.x, sp.y, sp.z), _ZERO, _ZERO, math.radians(sp.yaw_deg))
        if isinstance(sp, FullStateSetpoint):
            return Reference(sp.position, sp.velocity, sp.acceleration, quaternion_yaw(sp.orientation))
        return None

    # ------------------------------------------------------------------ physics
    def _cut_motors(self) -> None:
        self._segment = None
        self._disarm_after_segment = False
        self._notify_stop_at = None
        self.mode = Mode.FALLING if self.airborne else Mode.IDLE
        if self.mode is Mode.IDLE:
            self.velocity = [0.0, 0.0, 0.0]
            self.acceleration = [0.0, 0.0, 0.0]

    def _track(self, ref: Reference, dt: float, use_position: bool) -> None:
        # per axis in scalars: 15 drones at 480 Hz make this the sim's innermost loop
        c = self.config
        kp = c.position_gain if use_position else 0.0
        kd = c.velocity_gain
        p, v, a = self.position, self.velocity, self.acceleration
        rp, rv, ra = ref.position, ref.velocity, ref.acceleration
        cx = ra[0] + kp * (rp[0] - p[0]) + kd * (rv[0] - v[0])
        cy = ra[1] + kp * (rp[1] - p[1]) + kd * (rv[1] - v[1])
        cz = ra[2] + kp * (rp[2] - p[2]) + kd * (rv[2] - v[2])
        norm = math.hypot(cx, cy, cz)
        if norm > c.max_acceleration:
            scale = c.max_acceleration / norm
            cx, cy, cz = cx * scale, cy * scale, cz * scale
        alpha = _response(dt, c.response_time_s)
        for i, cmd in ((0, cx), (1, cy), (2, cz)):
            a[i] += alpha * (cmd - a[i])
            v[i] += a[i] * dt
            p[i] += v[i] * dt
        if p[2] < c.floor_z:
            p[2] = c.floor_z
            v[2] = max(v[2], 0.0)
            a[2] = max(a[2], 0.0)
        if ref.yaw != self.yaw:  # already there: nothing to turn (and no two atan2 per step)
            beta = _response(dt, c.yaw_response_time_s)
            self.yaw = wrap_angle(self.yaw + beta * wrap_angle(ref.yaw - self.yaw))

    def _fall(self, dt: float) -> None:
        if self.mode is Mode.IDLE:
            return
        p, v = self.position, self.velocity
        self.acceleration = [0.0, 0.0, -self.config.gravity]
        v[2] -= self.config.gravity * dt
        for i in range(3):
            p[i] += v[i] * dt
        if p[2] <= self.config.floor_z:
            p[2] = self.config.floor_z
            self.velocity = [0.0, 0.0, 0.0]
            self.acceleration = [0.0, 0.0, 0.0]
            self.mode = Mode.IDLE
