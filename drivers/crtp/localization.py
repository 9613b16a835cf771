"""Localization, port 6 (cflib/crazyflie/localization.py; firmware crtp_localization_service.c).

Channel 0 is the external position `<fff>` (m). Channel 1 is generic: a type
byte, then EXT_POSE (8) `<fffffff>` (x, y, z m, qx, qy, qz, qw), EXT_POSE_PACKED
(9) with up to two 11-byte items {uint8 id, int16 x, y, z mm, uint32 compressed
quaternion} (the firmware applies the item whose id is the last byte of its
radio address and hands the others to peer localization), and the legacy
EMERGENCY_STOP (3) that firmware before CRTP protocol 12 takes here.
cflib has no packed-pose sender; the layout is the firmware's extPosePackedItem.
"""

from __future__ import annotations

import math
import struct
from collections.abc import Iterable
from dataclasses import dataclass

from drivers.crtp.emergency import LOCALIZATION_EMERGENCY_STOP, EmergencyStop
from drivers.crtp.packet import MAX_PAYLOAD, CrtpPacket, CrtpPort, DecodeError, error, unpack_exact
from drivers.crtp.quaternion import compress_quaternion, decompress_quaternion

POSITION_CHANNEL = 0
GENERIC_CHANNEL = 1

TYPE_EXT_POSE = 8
TYPE_EXT_POSE_PACKED = 9

_PACKED_ITEM = "<BhhhI"
PACKED_ITEM_SIZE = struct.calcsize(_PACKED_ITEM)  # 11
MAX_PACKED_ITEMS = (MAX_PAYLOAD - 1) // PACKED_ITEM_SIZE  # 2


@dataclass(frozen=True)
class ExternalPosition:
    """Position from an external system (m), fed to the drone's estimator."""

    x: float
    y: float
    z: float

    def encode(self) -> CrtpPacket:
        return CrtpPacket(CrtpPort.LOCALIZATION, POSITION_CHANNEL, struct.pack("<fff", self.x, self.y, self.z))


@dataclass(frozen=True)
class ExternalPose:
    """Position (m) and orientation quaternion (qx, qy, qz, qw) from an external system."""

    x: float
    y: float
    z: float
    qx: float
    qy: float
    qz: float
    qw: float

    def encode(self) -> CrtpPacket:
        return CrtpPacket(
            CrtpPort.LOCALIZATION,
            GENERIC_CHANNEL,
            struct.pack("<Bfffffff", TYPE_EXT_POSE, self.x, self.y, self.z, self.qx, self.qy, self.qz, self.qw),
        )


@dataclass(frozen=True)
class PackedPose:
    """One drone's pose in an ExternalPosePacked: `drone_id` is the last byte of its radio address."""

    drone_id: int
    position: tuple[float, float, float]
    quaternion: tuple[float, float, float, float]


def _mm(value: float, field: str) -> int:
    """Metres to int16 millimetres, truncated toward zero as the C cast in crazyflie_cpp does."""
    if not math.isfinite(value):
        raise ValueError(f"{field} must be finite, found {value}")
    mm = int(value * 1000)
    if not -32768 <= mm <= 32767:
        raise ValueError(f"{field} = {value} m does not fit int16 millimetres (|v| <= 32.767)")
    return mm


@dataclass(frozen=True)
class ExternalPosePacked:
    """Poses of up to two drones in one packet (broadcast, so one packet serves two drones)."""

    poses: tuple[PackedPose, ...]

    def encode(self) -> CrtpPacket:
        if not 1 <= len(self.poses) <= MAX_PACKED_ITEMS:
            raise ValueError(f"a packed-pose packet holds 1 to {MAX_PACKED_ITEMS} poses, found {len(self.poses)}")
        payload = bytearray(struct.pack("<B", TYPE_EXT_POSE_PACKED))
        for i, pose in enumerate(self.poses):
            if not 0 <= pose.drone_id <= 0xFF:
                raise ValueError(f"poses[{i}].drone_id must be 0-255, found {pose.drone_id}")
            x, y, z = (_mm(v, f"poses[{i}].position.{a}") for v, a in zip(pose.position, "xyz"))
            payload += struct.pack(_PACKED_ITEM, pose.drone_id, x, y, z, compress_quaternion(pose.quaternion))
        return CrtpPacket(CrtpPort.LOCALIZATION, GENERIC_CHANNEL, bytes(payload))


def pack_poses(poses: Iterable[PackedPose]) -> list[ExternalPosePacked]:
    """Split any number of poses into packed-pose packets of at most two."""
    items = list(poses)
    return [ExternalPosePacked(tuple(items[i : i + MAX_PACKED_ITEMS])) for i in range(0, len(items), MAX_PACKED_ITEMS)]


def packed_pose_ids(packet: CrtpPacket) -> frozenset[int] | None:
    """The drone ids a well-formed packed-pose packet holds poses for; None for any other packet."""
    body = packet.payload[1:]
    if (packet.port != CrtpPort.LOCALIZATION or packet.channel != GENERIC_CHANNEL or not body
            or packet.payload[0] != TYPE_EXT_POSE_PACKED or len(body) % PACKED_ITEM_SIZE):
        return None
    return frozenset(body[::PACKED_ITEM_SIZE])


LocalizationMessage = ExternalPosition | ExternalPose | ExternalPosePacked | EmergencyStop


def decode_localization(packet: CrtpPacket) -> LocalizationMessage | DecodeError:
    """Decode a port-6 packet."""
    if packet.channel == POSITION_CHANNEL:
        values = unpack_exact("<fff", packet, "external position")
        return values if isinstance(values, DecodeError) else ExternalPosition(*values)
    if packet.channel != GENERIC_CHANNEL:
        return error("channel", f"localization channel {packet.channel} is not supported (0 and 1 are)", packet)
    if not packet.payload:
        return error("length", "generic localization packet without a type byte", packet)
    kind = packet.payload[0]
    if kind == TYPE_EXT_POSE:
        values = unpack_exact("<Bfffffff", packet, "external pose")
        return values if isinstance(values, DecodeError) else ExternalPose(*values[1:])
    if kind == LOCALIZATION_EMERGENCY_STOP:
        values = unpack_exact("<B", packet, "emergency stop")
        return values if isinstance(values, DecodeError) else EmergencyStop("localization")
    if kind == TYPE_EXT_POSE_PACKED:
        body = packet.payload[1:]
        if not body or len(body) % PACKED_ITEM_SIZE:
            return error(
                "length",
                f"packed external pose: expected 1 + k*{PACKED_ITEM_SIZE} payload bytes (k = 1..{MAX_PACKED_ITEMS}), "
                f"found {len(packet.payload)}",
                packet,
            )
        poses = []
        for offset in range(0, len(body), PACKED_ITEM_SIZE):
            drone_id, x, y, z, quat = struct.unpack_from(_PACKED_ITEM, body, offset)
            poses.append(PackedPose(drone_id, (x / 1000.0, y / 1000.0, z / 1000.0), decompress_quaternion(quat)))
        return ExternalPosePacked(tuple(poses))
    return error("type", f"unsupported generic localization type {kind}", packet)
