"""Decode any supported CRTP packet into a typed message, or a DecodeError with a reason.

`decode` never raises: a wrong length, an unknown type, an unsupported port or
channel, an empty or oversized frame all come back as `DecodeError`.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

from drivers.crtp.commander import CommanderMessage, decode_commander
from drivers.crtp.emergency import EmergencyStop, decode_supervisor
from drivers.crtp.high_level import HighLevelMessage, decode_high_level
from drivers.crtp.localization import LocalizationMessage, decode_localization
from drivers.crtp.packet import CrtpPacket, CrtpPort, DecodeError, error

NULL_CHANNEL = 3


@dataclass(frozen=True)
class NullPacket:
    """Link-control null packet (header 0xFF, no payload): the Crazyradio's poll for downlink data
    and cflib's UDP scan probe. It carries no command."""

    def encode(self) -> CrtpPacket:
        return CrtpPacket(CrtpPort.LINKCTRL, NULL_CHANNEL, b"")


def _decode_link_control(packet: CrtpPacket) -> NullPacket | DecodeError:
    if packet.channel == NULL_CHANNEL and not packet.payload:
        return NullPacket()
    return error("channel", f"unsupported link-control packet on channel {packet.channel}", packet)


CrtpMessage = CommanderMessage | HighLevelMessage | LocalizationMessage | EmergencyStop | NullPacket

_DECODERS: dict[int, Callable[[CrtpPacket], object]] = {
    CrtpPort.COMMANDER_GENERIC: decode_commander,
    CrtpPort.SETPOINT_HL: decode_high_level,
    CrtpPort.LOCALIZATION: decode_localization,
    CrtpPort.SUPERVISOR: decode_supervisor,
    CrtpPort.LINKCTRL: _decode_link_control,
}


def decode(data: bytes | CrtpPacket) -> CrtpMessage | DecodeError:
    """Raw bytes (header + payload) or a CrtpPacket -> a message dataclass or a DecodeError."""
    packet = CrtpPacket.from_bytes(data) if not isinstance(data, CrtpPacket) else data
    if isinstance(packet, DecodeError):
        return packet
    decoder = _DECODERS.get(packet.port)
    if decoder is None:
        known = packet.port in CrtpPort._value2member_map_
        name = f" ({CrtpPort(packet.port).name})" if known else " (no such port)"
        return error("port", f"unsupported CRTP port {packet.port}{name}", packet)
    return decoder(packet)  # type: ignore[return-value]
