"""The one radio-driver interface: the mocked Crazyradio and the cflib-backed radio both implement it.

A `RadioDriver` opens a `Link` per URI. A link to a drone's address is unicast;
a link to the broadcast address (radio://D/CH/RATE/FFE7E7E7E7) reaches every
drone on that channel and data rate. The radio manager encodes messages with
`drivers.crtp` and calls `link.send(message.encode())`; it never needs to know
which driver is behind the link.
"""

from __future__ import annotations

from abc import ABC, abstractmethod
from dataclasses import dataclass

from drivers.crtp import CrtpPacket


class LinkError(Exception):
    """A link could not be opened or has failed (no Crazyradio, socket error, closed link)."""


@dataclass(frozen=True)
class LinkStats:
    """Counters of one link. A count a driver cannot observe is None (e.g. delivery over UDP).

    sent: packets handed to the link; delivered: deliveries to a drone (a broadcast
    counts once per drone reached); lost: deliveries that did not arrive;
    dropped: packets refused because the radio's packet budget was exhausted;
    latency_*: from send to arrival, seconds (sim seconds for the mock).
    """

    uri: str
    sent: int
    delivered: int | None
    lost: int | None
    dropped: int
    latency_mean_s: float | None
    latency_max_s: float | None
    errors: int = 0
    last_error: str | None = None

    @property
    def loss_rate(self) -> float | None:
        """lost / (delivered + lost), or None when unknown or nothing was attempted."""
        if self.delivered is None or self.lost is None or self.delivered + self.lost == 0:
            return None
        return self.lost / (self.delivered + self.lost)


class Link(ABC):
    """One open link (a drone, or a broadcast address)."""

    uri: str

    @abstractmethod
    def send(self, packet: CrtpPacket) -> bool:
        """Queue one packet; False if it was refused (budget exhausted, link failed or closed)."""

    @abstractmethod
    def stats(self) -> LinkStats:
        """A snapshot of this link's counters."""

    @abstractmethod
    def close(self) -> None:
        """Close the link; later sends return False."""


class RadioDriver(ABC):
    """Opens links by cflib-style URI."""

    @abstractmethod
    def connect(self, uri: str) -> Link:
        """Open a link; a malformed URI is an InputError, an unreachable one a LinkError."""

    @abstractmethod
    def close(self) -> None:
        """Close every link this driver opened."""

    def __enter__(self) -> RadioDriver:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()
