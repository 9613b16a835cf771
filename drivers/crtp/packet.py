"""The CRTP packet: one header byte (port, channel) and at most 30 payload bytes.

Wire layout, as cflib's `CRTPPacket` writes it (cflib/crtp/crtpstack.py) and the
firmware reads it (crtp.h):

    header = (port & 0x0F) << 4 | 0b11 << 2 | (channel & 0x03)

Bits 2-3 are set for the legacy bootloader; cflib's radio driver reuses them as
its safelink sequence bits on the air, so a decoder must ignore them (the
firmware does). Port 7 channel 0 is 0x7C, port 8 channel 0 is 0x8C, port 6
channel 1 is 0x6D.
"""

from __future__ import annotations

import struct
from dataclasses import dataclass
from enum import IntEnum

MAX_PAYLOAD = 30  # CRTP_MAX_DATA_SIZE in the firmware


class CrtpPort(IntEnum):
    """CRTP ports (cflib CRTPPort)."""

    CONSOLE = 0x00
    PARAM = 0x02
    COMMANDER = 0x03
    MEM = 0x04
    LOGGING = 0x05
    LOCALIZATION = 0x06
    COMMANDER_GENERIC = 0x07
    SETPOINT_HL = 0x08
    SUPERVISOR = 0x09
    PLATFORM = 0x0D
    LINKCTRL = 0x0F


def header_byte(port: int, channel: int) -> int:
    """The header byte cflib sends for (port, channel), with the two legacy bits set."""
    return ((port & 0x0F) << 4) | (0b11 << 2) | (channel & 0x03)


@dataclass(frozen=True)
class CrtpPacket:
    """One CRTP packet. `payload` is what follows the header byte (0..30 bytes)."""

    port: int
    channel: int
    payload: bytes = b""

    def __post_init__(self) -> None:
        if not 0 <= self.port <= 0x0F:
            raise ValueError(f"CRTP port must be 0-15, found {self.port}")
        if not 0 <= self.channel <= 3:
            raise ValueError(f"CRTP channel must be 0-3, found {self.channel}")
        if len(self.payload) > MAX_PAYLOAD:
            raise ValueError(f"CRTP payload is at most {MAX_PAYLOAD} bytes, found {len(self.payload)}")

    @property
    def header(self) -> int:
        return header_byte(self.port, self.channel)

    def to_bytes(self) -> bytes:
        """Header byte then payload: what a Crazyradio transmits and what one UDP datagram carries."""
        return bytes((self.header,)) + bytes(self.payload)

    @classmethod
    def from_bytes(cls, data: bytes) -> CrtpPacket | DecodeError:
        """Split raw bytes into header and payload; an empty or oversized frame is a DecodeError."""
        raw = bytes(data)
        if not raw:
            return DecodeError("empty", "empty packet: no header byte", None, None, raw)
        if len(raw) - 1 > MAX_PAYLOAD:
            return DecodeError(
                "length",
                f"payload of {len(raw) - 1} bytes exceeds the CRTP maximum of {MAX_PAYLOAD}",
                raw[0] >> 4,
                raw[0] & 0x03,
                raw,
            )
        return cls(port=raw[0] >> 4, channel=raw[0] & 0x03, payload=raw[1:])


@dataclass(frozen=True)
class DecodeError:
    """Why a packet could not be decoded. Returned (never raised) by the decoders.

    kind: "empty", "length", "port", "channel" or "type" (a short category to count by);
    reason: a sentence for a person, naming what was expected and what was found.
    """

    kind: str
    reason: str
    port: int | None
    channel: int | None
    raw: bytes

    def __str__(self) -> str:
        return self.reason


def unpack_exact(fmt: str, packet: CrtpPacket, what: str) -> tuple | DecodeError:
    """struct.unpack of the whole payload, or a DecodeError naming the expected length."""
    expected = struct.calcsize(fmt)
    if len(packet.payload) != expected:
        return DecodeError(
            "length",
            f"{what}: expected {expected} payload bytes, found {len(packet.payload)}",
            packet.port,
            packet.channel,
            packet.to_bytes(),
        )
    return struct.unpack(fmt, packet.payload)


def error(kind: str, reason: str, packet: CrtpPacket) -> DecodeError:
    """A DecodeError about `packet`."""
    return DecodeError(kind, reason, packet.port, packet.channel, packet.to_bytes())
