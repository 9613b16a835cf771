"""High-level commander, port 8 channel 0 (cflib/crazyflie/high_level_commander.py; firmware crtp_commander_high_level.c).

The firmware plans smooth trajectories itself (7th-order polynomials) from one
packet: takeoff, land, go_to. Heights and positions are metres, yaw radians,
durations seconds. A command applies to a drone when its group_mask is 0 (all)
or shares a bit with the drone's own group mask.

cflib 0.1.34 sends GO_TO_2 (code 12, with a `linear` flag) to firmware with
protocol version >= 8 and GO_TO (code 4) to older firmware; both decode here,
and `GoTo.encode` writes GO_TO_2.
"""

from __future__ import annotations

import struct
from dataclasses import dataclass
from typing import ClassVar

from drivers.crtp.packet import CrtpPacket, CrtpPort, DecodeError, error, unpack_exact

HL_CHANNEL = 0
ALL_GROUPS = 0

COMMAND_SET_GROUP_MASK = 0
COMMAND_STOP = 3
COMMAND_GO_TO = 4
COMMAND_TAKEOFF_2 = 7
COMMAND_LAND_2 = 8
COMMAND_GO_TO_2 = 12


def _hl(payload: bytes) -> CrtpPacket:
    return CrtpPacket(CrtpPort.SETPOINT_HL, HL_CHANNEL, payload)


@dataclass(frozen=True)
class SetGroupMask:
    """Set the groups (bit mask) this drone belongs to."""

    group_mask: int

    def encode(self) -> CrtpPacket:
        return _hl(struct.pack("<BB", COMMAND_SET_GROUP_MASK, self.group_mask))


@dataclass(frozen=True)
class HighLevelStop:
    """Stop the current trajectory; the firmware turns the motors off."""

    group_mask: int = ALL_GROUPS

    def encode(self) -> CrtpPacket:
        return _hl(struct.pack("<BB", COMMAND_STOP, self.group_mask))


@dataclass(frozen=True)
class _Vertical:
    """A vertical move from the current x, y to absolute `height_m` in `duration_s` (TAKEOFF_2 / LAND_2 layout).

    With use_current_yaw the drone keeps its yaw (cflib sends this for yaw=None, with yaw_rad 0).
    """

    COMMAND: ClassVar[int]

    height_m: float
    duration_s: float
    yaw_rad: float = 0.0
    use_current_yaw: bool = False
    group_mask: int = ALL_GROUPS

    def encode(self) -> CrtpPacket:
        return _hl(struct.pack("<BBff?f", self.COMMAND, self.group_mask, self.height_m, self.yaw_rad,
                               self.use_current_yaw, self.duration_s))


@dataclass(frozen=True)
class Takeoff(_Vertical):
    """Vertical takeoff to absolute `height_m` in `duration_s`."""

    COMMAND: ClassVar[int] = COMMAND_TAKEOFF_2


@dataclass(frozen=True)
class Land(_Vertical):
    """Vertical landing to absolute `height_m` in `duration_s`."""

    COMMAND: ClassVar[int] = COMMAND_LAND_2


@dataclass(frozen=True)
class GoTo:
    """Fly to (x, y, z) m with yaw rad in duration_s; relative to the current setpoint if `relative`.

    `linear` asks for straight-line interpolation instead of the smooth polynomial.
    """

    x: float
    y: float
    z: float
    yaw_rad: float
    duration_s: float
    relative: bool = False
    linear: bool = False
    group_mask: int = ALL_GROUPS

    def encode(self) -> CrtpPacket:
        return _hl(
            struct.pack(
                "<BBBBfffff",
                COMMAND_GO_TO_2,
                self.group_mask,
                self.relative,
                self.linear,
                self.x,
                self.y,
                self.z,
                self.yaw_rad,
                self.duration_s,
            )
        )


HighLevelMessage = SetGroupMask | HighLevelStop | Takeoff | Land | GoTo


def decode_high_level(packet: CrtpPacket) -> HighLevelMessage | DecodeError:
    """Decode a port-8 packet."""
    if packet.channel != HL_CHANNEL:
        return error("channel", f"high-level commander uses channel 0, found {packet.channel}", packet)
    if not packet.payload:
        return error("length", "high-level commander packet without a command byte", packet)
    command = packet.payload[0]
    if command == COMMAND_SET_GROUP_MASK:
        values = unpack_exact("<BB", packet, "set-group-mask")
        return values if isinstance(values, DecodeError) else SetGroupMask(values[1])
    if command == COMMAND_STOP:
        values = unpack_exact("<BB", packet, "high-level stop")
        return values if isinstance(values, DecodeError) else HighLevelStop(values[1])
    if command in (COMMAND_TAKEOFF_2, COMMAND_LAND_2):
        cls = Takeoff if command == COMMAND_TAKEOFF_2 else Land
        values = unpack_exact("<BBff?f", packet, cls.__name__.lower())
        if isinstance(values, DecodeError):
            return values
        _, group, height, yaw, use_current_yaw, duration = values
        return cls(height, duration, yaw, bool(use_current_yaw), group)
    if command == COMMAND_GO_TO_2:
        values = unpack_exact("<BBBBfffff", packet, "go_to")
        if isinstance(values, DecodeError):
            return values
        _, group, relative, linear, x, y, z, yaw, duration = values
        return GoTo(x, y, z, yaw, duration, bool(relative), bool(linear), group)
    if command == COMMAND_GO_TO:
        values = unpack_exact("<BBBfffff", packet, "go_to (legacy)")
        if isinstance(values, DecodeError):
            return values
        _, group, relative, x, y, z, yaw, duration = values
        return GoTo(x, y, z, yaw, duration, bool(relative), False, group)
    return error("type", f"unsupported high-level command {command}", packet)
