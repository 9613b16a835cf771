"""The real-radio driver: cflib's own link drivers behind the `RadioDriver` interface.

`radio://...` goes to a Crazyradio through cflib's RadioDriver, `udp://...` to
the sim (or CrazySim) through cflib's UdpDriver; both come from
`cflib.crtp.get_link_driver`. cflib is an optional extra (`pip install -e
".[radio]"`), imported only when a CflibRadioDriver is made.

Broadcast: cflib's Python radio driver waits for an acknowledgement on every
packet, which no drone sends for the broadcast address, so a link to
radio://D/CH/RATE/FFE7E7E7E7 is emulated by sending the packet on every link
this driver has open on that dongle, channel and data rate (one unicast each).

Each link sends from a thread of its own (CflibLink says why); cflib's error
callback (packets lost, dongle unplugged) is counted in the link's stats.
"""

from __future__ import annotations

import threading
import time
from collections import deque
from types import ModuleType

from drivers.crtp import CrtpPacket, CrtpPort, packed_pose_ids
from drivers.crtp.commander import SETPOINT_CHANNEL, TYPE_STOP
from drivers.crtp.localization import POSITION_CHANNEL, TYPE_EXT_POSE, TYPE_EXT_POSE_PACKED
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


SEND_QUEUE = 32  # commands a link holds for its thread (streamed setpoints and poses keep only their newest)
DRAIN_EVERY_S = 0.1  # how often an idle link empties cflib's receive queue
CLOSE_WAIT_S = 2.5  # what close waits for the queued packets (a final stop or land) to reach cflib
HANDOVER_WAIT_S = 0.2  # and then for cflib's link thread to take the last one


def stream_of(packet: CrtpPacket) -> tuple[int, ...] | None:
    """The stream a packet belongs to when only its newest matters (a setpoint, an external pose: one behind a
    newer one is stale); None for a command (high-level, stop, emergency, notify-stop), which is always sent."""
    kind = packet.payload[0] if packet.payload else None
    if packet.port == CrtpPort.COMMANDER or (packet.port == CrtpPort.COMMANDER_GENERIC
                                             and packet.channel == SETPOINT_CHANNEL and kind != TYPE_STOP):
        return (CrtpPort.COMMANDER_GENERIC,)
    if packet.port == CrtpPort.LOCALIZATION and (packet.channel == POSITION_CHANNEL or kind == TYPE_EXT_POSE):
        return (CrtpPort.LOCALIZATION,)
    if packet.port == CrtpPort.LOCALIZATION and kind == TYPE_EXT_POSE_PACKED:
        return (CrtpPort.LOCALIZATION, *sorted(packed_pose_ids(packet) or ()))
    return None


class CflibLink(Link):
    """One cflib link driver instance (one drone, radio or UDP), fed by a thread of its own.

    cflib's RadioDriver.send_packet waits up to 2 s for room in its one-packet queue, and a drone that stops
    acknowledging keeps that queue full (cflib's link thread retries the packet it holds). Called from the
    radio manager's loop, one fading drone would hold back every other drone's setpoints for that long. So
    `send` only queues and this link's thread hands the packets to cflib in order. A streamed setpoint or pose
    replaces the queued one of its stream (`stream_of`), and a command (a land, an emergency stop) drops the
    queued setpoints and poses: behind a link that stalls, neither waits behind stale traffic, and no stale
    setpoint follows a land. Commands are refused when SEND_QUEUE of them wait. The thread also empties
    cflib's receive queue, which has no bound and which nothing else reads here (no cflib Crazyflie object).

    A link error (cflib's callback: too many packets lost, a refused datagram, an unplugged dongle) is counted
    with its message, and the link goes on: cflib's radio thread keeps retrying, and a drone that comes back
    in range acknowledges again.
    """

    def __init__(self, uri: str, driver: object, packet_class: type) -> None:
        self.uri = uri
        self._driver = driver
        self._packet_class = packet_class
        self._changed = threading.Condition()
        self._queue: deque[tuple[tuple[int, ...] | None, CrtpPacket]] = deque()  # (its stream_of, the packet)
        self._busy = False  # the thread holds a packet cflib has not taken yet
        self._sent = 0
        self._refused = 0
        self._errors = 0
        self._last_error: str | None = None
        self._closed = False
        self._thread = threading.Thread(target=self._pump, name=f"cflib {uri}", daemon=True)
        self._thread.start()

    def on_link_error(self, message: str) -> None:
        """cflib's link_error_callback (called from its threads)."""
        with self._changed:
            self._errors += 1
            self._last_error = message

    def send(self, packet: CrtpPacket) -> bool:
        stream = stream_of(packet)
        with self._changed:
            # a command drops every queued setpoint and pose; a setpoint or pose, the queued one of its stream
            kept = deque(item for item in self._queue
                         if item[0] is None or (stream is not None and item[0] != stream))
            if self._closed or (stream is None and len(kept) >= SEND_QUEUE):
                self._refused += 1
                return False
            kept.append((stream, packet))
            self._queue = kept
            self._changed.notify_all()
        return True

    def _pump(self) -> None:
        while True:
            with self._changed:
                self._changed.wait_for(lambda: self._queue or self._closed, DRAIN_EVERY_S)
                if self._closed and not self._queue:
                    return
                packet = self._queue.popleft()[1] if self._queue else None
                self._busy = packet is not None
            try:
                accepted = None if packet is None else self._driver.send_packet(
                    self._packet_class(packet.header, packet.payload))
                while self._driver.receive_packet(0) is not None:  # an idle radio link still brings acks back
                    pass
            except Exception as exc:  # noqa: BLE001  # cflib's drivers raise bare exceptions; the thread must live
                self.on_link_error(f"{type(exc).__name__}: {exc}")
                accepted = False
            if packet is None:
                continue
            with self._changed:
                self._busy = False
                if accepted is False:  # the radio driver's 2 s passed with its queue full, or it raised
                    self._refused += 1
                else:
                    self._sent += 1
                self._changed.notify_all()

    def flush(self, timeout_s: float) -> bool:
        """Wait until cflib has taken every queued packet; False when timeout_s passed first."""
        with self._changed:
            return self._changed.wait_for(lambda: not self._queue and not self._busy, timeout_s)

    def stats(self) -> LinkStats:
        with self._changed:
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
        with self._changed:
            if self._closed:
                return
            self._closed = True
            self._changed.notify_all()
        self._thread.join(CLOSE_WAIT_S)
        with self._changed:
            self._queue.clear()  # not sent in time (a link that stalls): the thread ends after the packet it holds
        # the thread's last packet is in cflib's one-packet queue, which RadioDriver.close empties: give cflib's
        # link thread a moment to put it on air (a final stop or land)
        waiting = getattr(self._driver, "out_queue", None)
        deadline = time.monotonic() + HANDOVER_WAIT_S
        while waiting is not None and not waiting.empty() and time.monotonic() < deadline:
            time.sleep(0.005)
        self._driver.close()


class _FanOutLink(Link):
    """Broadcast emulated as one unicast per open link on the same dongle, channel and data rate.

    A packed-pose packet goes only to the drones whose poses it holds: a Crazyflie applies the item with its
    own id and gives the others to peer localization, so sending it to all of them (one unicast each) would
    cost a pose cycle N x N/2 packets instead of N.
    """

    def __init__(self, uri: str, radio: RadioUri, owner: CflibRadioDriver) -> None:
        self.uri = uri
        self._radio = radio
        self._owner = owner
        self._sent = 0
        self._refused = 0
        self._closed = False

    def send(self, packet: CrtpPacket) -> bool:
        targets = [] if self._closed else self._owner.unicast_links_on(self._radio, packed_pose_ids(packet))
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

    def unicast_links_on(self, radio: RadioUri, ids: frozenset[int] | None = None) -> list[Link]:
        """Open unicast radio links on the same dongle, channel and data rate as `radio` (ids given: only
        those to the drones with these ids, the last byte of their address)."""
        return [
            self._links[uri]
            for uri, r in self._radio_of.items()
            if (r.dongle, r.channel, r.datarate) == (radio.dongle, radio.channel, radio.datarate)
            and (ids is None or r.drone_id in ids)
        ]

    def close(self) -> None:
        for link in self._links.values():
            link.close()
        self._links.clear()
        self._radio_of.clear()
