"""Emergency stop in its two wire forms, and the supervisor port (9) decoder.

cflib's Supervisor.send_emergency_stop sends port 9 channel 1 command 0x03 to
firmware with CRTP protocol >= 12 and falls back to the localization generic
channel (port 6 channel 1, type 3) for older firmware. Both cut the motors.
"""

from __future__ import annotations

import struct
from dataclasses import dataclass

from drivers.crtp.packet import CrtpPacket, CrtpPort, DecodeError, error, unpack_exact

SUPERVISOR_COMMAND_CHANNEL = 1
SUPERVISOR_EMERGENCY_STOP = 0x03
LOCALIZATION_GENERIC_CHANNEL = 1
LOCALIZATION_EMERGENCY_STOP = 3


@dataclass(frozen=True)
class EmergencyStop:
    """Cut the motors now. `via` picks the wire form: "supervisor" (CRTP protocol >= 12) or
    "localization" (older firmware); a drone reacts the same to both."""

    via: str = "supervisor"

    def __post_init__(self) -> None:
        if self.via not in ("supervisor", "localization"):
            raise ValueError(f"EmergencyStop.via must be 'supervisor' or 'localization', found {self.via!r}")

    def encode(self) -> CrtpPacket:
        if self.via == "localization":
            return CrtpPacket(
                CrtpPort.LOCALIZATION, LOCALIZATION_GENERIC_CHANNEL, struct.pack("<B", LOCALIZATION_EMERGENCY_STOP)
            )
        return CrtpPacket(CrtpPort.SUPERVISOR, SUPERVISOR_COMMAND_CHANNEL, struct.pack("<B", SUPERVISOR_EMERGENCY_STOP))


def decode_supervisor(packet: CrtpPacket) -> EmergencyStop | DecodeError:
    """Decode a port-9 packet; of the supervisor commands only the emergency stop is supported."""
    if packet.channel != SUPERVISOR_COMMAND_CHANNEL:
        return error("channel", f"supervisor commands use channel 1, found {packet.channel}", packet)
    if not packet.payload:
        return error("length", "supervisor packet without a command byte", packet)
    if packet.payload[0] != SUPERVISOR_EMERGENCY_STOP:
        return error("type", f"unsupported supervisor command {packet.payload[0]}", packet)
    values = unpack_exact("<B", packet, "supervisor emergency stop")
    return values if isinstance(values, DecodeError) else EmergencyStop("supervisor")
