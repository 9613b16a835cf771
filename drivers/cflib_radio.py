"""The real-radio driver: cflib's own link drivers behind the `RadioDriver` interface.

`radio://...` goes to a Crazyradio through cflib's RadioDriver, `udp://...` to
the sim (or CrazySim) through cflib's UdpDriver; both come from
`cflib.crtp.get_link_driver`. cflib is an optional extra (`pip install -e
".[radio]"`), imported only when a CflibRadioDriver is made.

Broadcast: cflib's Python radio driver waits for an acknowledgement on every
packet, which no drone sends for the broadcast address, so a link to
radio://D/CH/RATE/FFE7E7E7E7 is emulated by sending the packet on every link
this driver has open on that dongle, channel and data rate (one unicast each).

cflib runs one thread per link; its error callback (link lost, dongle
unplugged) marks the link failed, after which `send` returns False.
"""

from __future__ import annotations

import threading
from types import ModuleType

from drivers.crtp import CrtpPacket
from drivers.link import Link, LinkError, LinkStats, RadioDriver
from drivers.uri import RadioUri, parse_link_uri
from groundstation.errors import InputError

_INIT_LOCK = threading.Lock()


def import_cflib_crtp() -> ModuleType:
    """cflib.crtp with its drivers initialised once; a clear InputError when cflib is missing."""
    try:
        import cflib.crtp as crtp
    except ImportError as exc:
        raise InputError(
            'the real-radio driver needs cflib, an optional extra: pip install -e ".[radio]"',
            where="drivers.radio",
        ) from exc
    with _INIT_LOCK:
        # init_drivers appends to a module-level list: calling it twice would list every driver twice
        if not crtp.CLASSES:
            crtp.init_drivers()
    return crtp


class CflibLink(Link):
    """One cflib link driver instance (one drone, radio or UDP)."""

    def __init__(self, uri: str, driver: object, packet_class: type) -> None:
        self.uri = uri
        self._driver = driver
        self._packet_class = packet_class
        self._lock = threading.Lock()
        self._sent = 0
        self._refused = 0
        self._errors = 0
        self._last_error: str | None = None
        self._closed = False

    def on_link_error(self, message: str) -> None:
        """cflib's link_error_callback (called from its threads)."""
        with self._lock:
            self._errors += 1
            self._last_error = message

    def send(self, packet: CrtpPacket) -> bool:
        with self._lock:
            if self._closed or self._errors:
                self._refused += 1
                return False
        pk = self._packet_class(packet.header, packet.payload)
        accepted = self._driver.send_packet(pk)  # the radio driver returns False when its queue stayed full
        with self._lock:
            if accepted is False or self._errors:
                self._refused += 1
                return False
            self._sent += 1
        return True

    def stats(self) -> LinkStats:
        with self._lock:
            return LinkStats(
                uri=self.uri,
                sent=self._sent,
                delivered=None,  # neither cflib driver reports per-packet delivery to its caller
                lost=None,
                dropped=self._refused,
                latency_mean_s=None,
                latency_max_s=None,
                errors=self._errors,
                last_error=self._last_error,
            )

    def close(self) -> None:
        with self._lock:
            if self._closed:
                return
            self._closed = True
        self._driver.close()


class _FanOutLink(Link):
    """Broadcast emulated as one unicast per open link on the same dongle, channel and data rate."""

    def __init__(self, uri: str, radio: RadioUri, owner: CflibRadioDriver) -> None:
        self.uri = uri
        self._radio = radio
        self._owner = owner
        self._sent = 0
        self._refused = 0
        self._closed = False

    def send(self, packet: CrtpPacket) -> bool:
        targets = [] if self._closed else self._owner.unicast_links_on(self._radio)
        results = [link.send(packet) for link in targets]
        if results and any(results):
            self._sent += 1
            return True
        self._refused += 1
        return False

    def stats(self) -> LinkStats:
        return LinkStats(self.uri, self._sent, None, None, self._refused, None, None)

    def close(self) -> None:
        self._closed = True


class CflibRadioDriver(RadioDriver):
    """Real Crazyradio (radio://) and CRTP-over-UDP (udp://) links through cflib."""

    def __init__(self) -> None:
        self._crtp = import_cflib_crtp()
        from cflib.crtp.crtpstack import CRTPPacket

        self._packet_class = CRTPPacket
        self._links: dict[str, Link] = {}
        self._radio_of: dict[str, RadioUri] = {}

    def connect(self, uri: str) -> Link:
        target = parse_link_uri(uri)
        if uri in self._links:
            raise LinkError(f"{uri} is already open")
        if isinstance(target, RadioUri) and target.is_broadcast:
            link: Link = _FanOutLink(uri, target, self)
        else:
            holder: list[CflibLink] = []

            def on_error(message: str) -> None:
                if holder:
                    holder[0].on_link_error(message)

            try:
                driver = self._crtp.get_link_driver(uri, link_error_callback=on_error)
            except Exception as exc:  # cflib raises bare Exception, e.g. "Cannot find a Crazyradio Dongle"
                raise LinkError(f"cflib could not open {uri}: {exc}") from exc
            if driver is None:
                raise LinkError(f"no cflib link driver accepts {uri}")
            link = CflibLink(uri, driver, self._packet_class)
            holder.append(link)
            if isinstance(target, RadioUri):
                self._radio_of[uri] = target
        self._links[uri] = link
        return link

    def unicast_links_on(self, radio: RadioUri) -> list[Link]:
        """Open unicast radio links on the same dongle, channel and data rate as `radio`."""
        return [
            self._links[uri]
            for uri, r in self._radio_of.items()
            if (r.dongle, r.channel, r.datarate) == (radio.dongle, radio.channel, radio.datarate)
        ]

    def close(self) -> None:
        for link in self._links.values():
            link.close()
        self._links.clear()
        self._radio_of.clear()
