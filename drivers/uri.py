"""cflib-style link URIs: `radio://<dongle>/<channel>/<250K|1M|2M>/<address>` and `udp://<host>:<port>`.

Parsing follows cflib's RadioDriver.parse_uri: channel defaults to 2, data rate
to 2M, address to E7E7E7E7E7, and a short hex address is left-padded with
zeros. Unlike cflib, anything it would silently accept but misread (an unknown
data rate, channel 200, a non-hex address) is an InputError naming the URI.
Crazyswarm numbers drones E7E7E7E7<id>; FFE7E7E7E7 is the broadcast address.
"""

from __future__ import annotations

import re
from dataclasses import dataclass
from urllib.parse import ParseResult, parse_qs, urlparse

from groundstation.errors import InputError

DATA_RATES = ("250K", "1M", "2M")
DEFAULT_ADDRESS = 0xE7E7E7E7E7
BROADCAST_ADDRESS = 0xFFE7E7E7E7
MAX_CHANNEL = 125
MAX_DONGLE = 15  # Crazyradio dongles one machine addresses, as the mission schema allows


@dataclass(frozen=True)
class RadioUri:
    """A Crazyradio link: dongle index, RF channel (0-125), data rate, 40-bit address."""

    dongle: int
    channel: int
    datarate: str
    address: int
    query: tuple[tuple[str, str], ...] = ()

    @property
    def is_broadcast(self) -> bool:
        return self.address == BROADCAST_ADDRESS

    @property
    def drone_id(self) -> int:
        """Last byte of the address: the id the firmware matches in packed poses."""
        return self.address & 0xFF

    @property
    def air(self) -> tuple[int, str]:
        """(channel, data rate): drones that share it hear the same broadcasts."""
        return (self.channel, self.datarate)

    def __str__(self) -> str:
        return f"radio://{self.dongle}/{self.channel}/{self.datarate}/{self.address:010X}"


@dataclass(frozen=True)
class UdpUri:
    """A CRTP-over-UDP link (cflib's udp driver; one CRTP packet per datagram)."""

    host: str
    port: int

    def __str__(self) -> str:
        return f"udp://{self.host}:{self.port}"


def _digits(text: str) -> bool:
    """ASCII digits only: str.isdigit also takes full-width and other scripts' digits, which int() reads."""
    return text.isascii() and text.isdigit()


def _parsed(uri: str, where: str) -> ParseResult:
    try:
        return urlparse(uri)
    except ValueError as exc:  # an unclosed "[" of an IPv6 host: "Invalid IPv6 URL"
        raise InputError(f"{exc} in {uri!r}", where=where) from None


def parse_radio_uri(uri: str, *, where: str = "uri") -> RadioUri:
    """Parse `radio://0/80/2M/E7E7E7E701`; raise InputError naming `where` when it is not one."""
    if not isinstance(uri, str) or not uri.startswith("radio://"):
        raise InputError(f"expected a radio URI like radio://0/80/2M/E7E7E7E701, found {uri!r}", where=where)
    parsed = _parsed(uri, where)
    if not _digits(parsed.netloc) or int(parsed.netloc) > MAX_DONGLE:
        raise InputError(f"dongle must be a number 0-{MAX_DONGLE} (radio://0/...), found {parsed.netloc!r} in {uri!r}",
                         where=where)
    path = parsed.path.strip("/")
    parts = path.split("/") if path else []
    if len(parts) > 3:
        raise InputError(f"too many path parts in {uri!r}: expected radio://dongle/channel/datarate/address", where=where)
    channel = 2
    if parts:
        if not _digits(parts[0]) or not 0 <= int(parts[0]) <= MAX_CHANNEL:
            raise InputError(f"channel must be an integer 0-{MAX_CHANNEL}, found {parts[0]!r} in {uri!r}", where=where)
        channel = int(parts[0])
    datarate = "2M"
    if len(parts) > 1:
        if parts[1] not in DATA_RATES:
            raise InputError(
                f"data rate must be one of {', '.join(DATA_RATES)}, found {parts[1]!r} in {uri!r}", where=where
            )
        datarate = parts[1]
    address = DEFAULT_ADDRESS
    if len(parts) > 2:
        if not re.fullmatch(r"[0-9A-Fa-f]{1,10}", parts[2]):
            raise InputError(f"address must be up to 10 hex digits, found {parts[2]!r} in {uri!r}", where=where)
        address = int(parts[2], 16)
    query = tuple((k, v[-1]) for k, v in sorted(parse_qs(parsed.query).items()))
    return RadioUri(int(parsed.netloc), channel, datarate, address, query)


def parse_udp_uri(uri: str, *, where: str = "uri") -> UdpUri:
    """Parse `udp://127.0.0.1:19850`; raise InputError naming `where` when it is not one."""
    if not isinstance(uri, str) or not uri.startswith("udp://"):
        raise InputError(f"expected a UDP URI like udp://127.0.0.1:19850, found {uri!r}", where=where)
    parsed = _parsed(uri, where)
    try:
        port = parsed.port
    except ValueError:
        port = None
    if not parsed.hostname or not port or parsed.path not in ("", "/"):
        raise InputError(f"expected udp://HOST:PORT with a port 1-65535, found {uri!r}", where=where)
    return UdpUri(parsed.hostname, port)


def parse_link_uri(uri: str, *, where: str = "uri") -> RadioUri | UdpUri:
    """A radio:// or udp:// URI; anything else is an InputError."""
    if isinstance(uri, str) and uri.startswith("udp://"):
        return parse_udp_uri(uri, where=where)
    if isinstance(uri, str) and uri.startswith("radio://"):
        return parse_radio_uri(uri, where=where)
    raise InputError(f"expected a radio:// or udp:// URI, found {uri!r}", where=where)
