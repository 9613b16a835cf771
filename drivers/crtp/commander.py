"""Generic commander, port 7 (cflib/crazyflie/commander.py; firmware crtp_commander_generic.c).

Channel 0 carries setpoints `<B type, ...>`; channel 1 carries meta commands.
Units are the firmware's: the full-state packet holds millimetres, mm/s, mm/s^2
and milliradians/s in int16 (cflib multiplies by 1000 and truncates), the
position and velocity packets hold float metres with yaw in degrees.
"""

from __future__ import annotations

import math
import struct
from dataclasses import dataclass

from drivers.crtp.packet import CrtpPacket, CrtpPort, DecodeError, error, unpack_exact
from drivers.crtp.quaternion import compress_quaternion, decompress_quaternion

SETPOINT_CHANNEL = 0
META_CHANNEL = 1

TYPE_STOP = 0
TYPE_FULL_STATE = 6
TYPE_POSITION = 7
TYPE_VELOCITY_WORLD = 8
META_NOTIFY_SETPOINTS_STOP = 0

Vec3 = tuple[float, float, float]
Quat = tuple[float, float, float, float]

_INT16 = (-32768, 32767)


def _setpoint(payload: bytes) -> CrtpPacket:
    return CrtpPacket(CrtpPort.COMMANDER_GENERIC, SETPOINT_CHANNEL, payload)


def _milli(values: tuple[float, ...], field: str) -> tuple[int, ...]:
    """x1000 truncated toward zero, as cflib's int(v * 1000); out of int16 range is a ValueError."""
    out = []
    for axis, v in zip("xyz", values):
        if not math.isfinite(v):
            raise ValueError(f"{field}.{axis} must be finite, found {v}")
        m = int(v * 1000)
        if not _INT16[0] <= m <= _INT16[1]:
            raise ValueError(f"{field}.{axis} = {v} does not fit the firmware's int16 thousandths (|v| <= 32.767)")
        out.append(m)
    return tuple(out)


@dataclass(frozen=True)
class StopSetpoint:
    """Stop the motors (the drone falls if airborne)."""

    def encode(self) -> CrtpPacket:
        return _setpoint(struct.pack("<B", TYPE_STOP))


@dataclass(frozen=True)
class FullStateSetpoint:
    """Position m, velocity m/s, acceleration m/s^2, orientation (x, y, z, w), body rates rad/s.

    On the wire the rates are milliradians/s: cflib's docstring says degrees/s,
    but it multiplies by 1000 and the firmware reads milliradians, so rad/s is
    what arrives.
    """

    position: Vec3
    velocity: Vec3
    acceleration: Vec3
    orientation: Quat
    roll_rate_rad_s: float
    pitch_rate_rad_s: float
    yaw_rate_rad_s: float

    def encode(self) -> CrtpPacket:
        x, y, z = _milli(self.position, "position")
        vx, vy, vz = _milli(self.velocity, "velocity")
        ax, ay, az = _milli(self.acceleration, "acceleration")
        rr, pr, yr = _milli((self.roll_rate_rad_s, self.pitch_rate_rad_s, self.yaw_rate_rad_s), "rates")
        quat = compress_quaternion(self.orientation)
        return _setpoint(
            struct.pack("<BhhhhhhhhhIhhh", TYPE_FULL_STATE, x, y, z, vx, vy, vz, ax, ay, az, quat, rr, pr, yr)
        )


@dataclass(frozen=True)
class PositionSetpoint:
    """Absolute position (m) and yaw (degrees)."""

    x: float
    y: float
    z: float
    yaw_deg: float = 0.0

    def encode(self) -> CrtpPacket:
        return _setpoint(struct.pack("<Bffff", TYPE_POSITION, self.x, self.y, self.z, self.yaw_deg))


@dataclass(frozen=True)
class VelocityWorldSetpoint:
    """World-frame velocity (m/s) and yaw rate (degrees/s)."""

    vx: float
    vy: float
    vz: float
    yaw_rate_deg_s: float = 0.0

    def encode(self) -> CrtpPacket:
        return _setpoint(struct.pack("<Bffff", TYPE_VELOCITY_WORLD, self.vx, self.vy, self.vz, self.yaw_rate_deg_s))


@dataclass(frozen=True)
class NotifySetpointsStop:
    """Hand control back to the high-level commander once the last setpoint has been valid `remain_valid_ms`."""

    remain_valid_ms: int = 0

    def encode(self) -> CrtpPacket:
        return CrtpPacket(
            CrtpPort.COMMANDER_GENERIC,
            META_CHANNEL,
            struct.pack("<BI", META_NOTIFY_SETPOINTS_STOP, self.remain_valid_ms),
        )


CommanderMessage = StopSetpoint | FullStateSetpoint | PositionSetpoint | VelocityWorldSetpoint | NotifySetpointsStop


def decode_commander(packet: CrtpPacket) -> CommanderMessage | DecodeError:
    """Decode a port-7 packet (either channel)."""
    if not packet.payload:
        return error("length", "generic commander packet without a type byte", packet)
    kind = packet.payload[0]
    if packet.channel == SETPOINT_CHANNEL:
        if kind == TYPE_STOP:
            values = unpack_exact("<B", packet, "stop setpoint")
            return values if isinstance(values, DecodeError) else StopSetpoint()
        if kind == TYPE_FULL_STATE:
            values = unpack_exact("<BhhhhhhhhhIhhh", packet, "full-state setpoint")
            if isinstance(values, DecodeError):
                return values
            _, x, y, z, vx, vy, vz, ax, ay, az, quat, rr, pr, yr = values
            return FullStateSetpoint(
                position=(x / 1000.0, y / 1000.0, z / 1000.0),
                velocity=(vx / 1000.0, vy / 1000.0, vz / 1000.0),
                acceleration=(ax / 1000.0, ay / 1000.0, az / 1000.0),
                orientation=decompress_quaternion(quat),
                roll_rate_rad_s=rr / 1000.0,
                pitch_rate_rad_s=pr / 1000.0,
                yaw_rate_rad_s=yr / 1000.0,
            )
        if kind == TYPE_POSITION:
            values = unpack_exact("<Bffff", packet, "position setpoint")
            return values if isinstance(values, DecodeError) else PositionSetpoint(*values[1:])
        if kind == TYPE_VELOCITY_WORLD:
            values = unpack_exact("<Bffff", packet, "velocity-world setpoint")
            return values if isinstance(values, DecodeError) else VelocityWorldSetpoint(*values[1:])
        return error("type", f"unsupported generic commander setpoint type {kind}", packet)
    if packet.channel == META_CHANNEL:
        if kind == META_NOTIFY_SETPOINTS_STOP:
            values = unpack_exact("<BI", packet, "notify-setpoints-stop")
            return values if isinstance(values, DecodeError) else NotifySetpointsStop(values[1])
        return error("type", f"unsupported generic commander meta command {kind}", packet)
    return error("channel", f"generic commander has channels 0 and 1, found {packet.channel}", packet)
