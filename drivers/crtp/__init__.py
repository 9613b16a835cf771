"""CRTP codec: the packets cflib sends and the Crazyflie firmware decodes, byte for byte.

Each message is a frozen dataclass with `encode() -> CrtpPacket`; `decode(bytes)`
returns a message or a `DecodeError` (never raises). One module per port family.
"""

from drivers.crtp.codec import CrtpMessage, NullPacket, decode
from drivers.crtp.commander import (
    FullStateSetpoint,
    NotifySetpointsStop,
    PositionSetpoint,
    StopSetpoint,
    VelocityWorldSetpoint,
)
from drivers.crtp.emergency import EmergencyStop
from drivers.crtp.high_level import ALL_GROUPS, GoTo, HighLevelStop, Land, SetGroupMask, Takeoff
from drivers.crtp.localization import (
    ExternalPose,
    ExternalPosePacked,
    ExternalPosition,
    PackedPose,
    pack_poses,
    packed_pose_ids,
)
from drivers.crtp.packet import MAX_PAYLOAD, CrtpPacket, CrtpPort, DecodeError, header_byte
from drivers.crtp.quaternion import compress_quaternion, decompress_quaternion

__all__ = [
    "ALL_GROUPS",
    "MAX_PAYLOAD",
    "CrtpMessage",
    "CrtpPacket",
    "CrtpPort",
    "DecodeError",
    "EmergencyStop",
    "ExternalPose",
    "ExternalPosePacked",
    "ExternalPosition",
    "FullStateSetpoint",
    "GoTo",
    "HighLevelStop",
    "Land",
    "NotifySetpointsStop",
    "NullPacket",
    "PackedPose",
    "PositionSetpoint",
    "SetGroupMask",
    "StopSetpoint",
    "Takeoff",
    "VelocityWorldSetpoint",
    "compress_quaternion",
    "decode",
    "decompress_quaternion",
    "header_byte",
    "pack_poses",
    "packed_pose_ids",
]
