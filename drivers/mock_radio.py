"""A mocked Crazyradio on a simulated clock: the air shared by mocked dongles and virtual Crazyflies.

Model (deterministic for a given seed):
- A `RadioMedium` is the air. Receivers (virtual Crazyflies) register their
  radio URI; a packet sent on (channel, data rate) to an address reaches the
  receiver with that address, or, for the broadcast address FFE7E7E7E7, every
  receiver on that channel and data rate (none on another channel or rate).
- Each dongle (the number after radio://) transmits one packet at a time: a
  packet takes 1/packets_per_s[rate] of air time (about 1000 packets/s at 2M,
  the Crazyradio's practical ceiling), so streaming to many drones from one
  dongle queues up and adds latency; a packet that would wait longer than
  `max_queue_s` for air time is dropped (counted as `dropped`).
- After transmission each delivery is lost with probability `loss`, else it
  arrives `latency_s` + Gaussian(0, `jitter_s`) later (never before it was sent,
  and never before the previous packet of the same link to the same drone: a
  radio does not reorder).
- Delivery happens when the owner of the clock calls `deliver_due(now)`, i.e.
  when sim time passes the packet's arrival time; the world does this every
  physics step.
Conditions can differ per dongle and per drone (`set_dongle`, `set_conditions`),
e.g. one drone far away.

Across processes (the radio manager in one, the sim in another), the air is
the bus key sim/air/<channel>: the radio side registers the mission's drones
with `register_remote(uri)`, decides loss and arrival time as above, and
publishes what `take_relayed()` returns (AirPacket, one per delivery, counted
as delivered when relayed; the packets a step sends on one channel travel as
one AirBurst message); the sim side feeds each decoded AirPacket to `inject`,
which delivers it to the local drone when sim time passes its arrival time.
"""

from __future__ import annotations

import heapq
import itertools
import math
import random
import struct
import threading
from collections.abc import Callable, Mapping
from dataclasses import dataclass, field

from drivers.crtp import CrtpPacket
from drivers.link import Link, LinkStats, RadioDriver
from drivers.uri import BROADCAST_ADDRESS, DATA_RATES, MAX_CHANNEL, RadioUri, parse_radio_uri
from groundstation.bus.codec import MAX_MAGNITUDE, PayloadError
from groundstation.errors import InputError

DEFAULT_PACKETS_PER_S: Mapping[str, float] = {"2M": 1000.0, "1M": 500.0, "250K": 125.0}


@dataclass(frozen=True)
class LinkConditions:
    """Loss probability per delivery, mean latency (s) and latency jitter (Gaussian std, s)."""

    loss: float = 0.0
    latency_s: float = 0.001
    jitter_s: float = 0.0

    def __post_init__(self) -> None:
        if not (isinstance(self.loss, (int, float)) and 0.0 <= self.loss <= 1.0):
            raise InputError(f"expected a probability 0..1, found {self.loss!r}", where="radio.loss")
        for name in ("latency_s", "jitter_s"):
            value = getattr(self, name)
            if not (isinstance(value, (int, float)) and math.isfinite(value) and value >= 0.0):
                raise InputError(f"expected a non-negative number of seconds, found {value!r}", where=f"radio.{name}")


@dataclass(frozen=True)
class MockRadioConfig:
    """Default link conditions, the per-dongle packet budget per data rate, the queue bound and the RNG seed."""

    conditions: LinkConditions = field(default_factory=LinkConditions)
    packets_per_s: Mapping[str, float] = field(default_factory=lambda: dict(DEFAULT_PACKETS_PER_S))
    max_queue_s: float = 0.05
    seed: int = 0

    def __post_init__(self) -> None:
        for rate in DEFAULT_PACKETS_PER_S:
            value = self.packets_per_s.get(rate)
            if not (isinstance(value, (int, float)) and value > 0):
                raise InputError(f"expected a positive packet rate, found {value!r}", where=f"radio.packets_per_s.{rate}")
        if not self.max_queue_s >= 0:
            raise InputError(f"expected a non-negative number of seconds, found {self.max_queue_s!r}", where="radio.max_queue_s")


@dataclass
class _Counters:
    sent: int = 0
    delivered: int = 0
    lost: int = 0
    dropped: int = 0
    latency_sum: float = 0.0
    latency_max: float = 0.0
    last_arrival: dict[int, float] = field(default_factory=dict)  # by receiver address: keeps per-drone FIFO order


Receiver = Callable[[bytes], None]

AIR_PACKET_VERSION = 1
_AIR_HEADER = "<BBBQd"  # version, channel, data rate index, address, arrival time


@dataclass(frozen=True)
class AirPacket:
    """One delivery on the mocked air, as it travels between processes on sim/air/<channel>.

    Wire form (little-endian): u8 version 1, u8 channel, u8 data rate (0 250K, 1 1M, 2 2M),
    u64 destination address (40 bits used), f64 arrival time (sim s), then the CRTP
    frame (header byte + payload, 1-31 bytes).
    """

    channel: int
    datarate: str
    address: int
    arrival: float
    raw: bytes

    def encode(self) -> bytes:
        rate = DATA_RATES.index(self.datarate)
        return struct.pack(_AIR_HEADER, AIR_PACKET_VERSION, self.channel, rate, self.address, self.arrival) + self.raw

    @classmethod
    def decode(cls, payload: bytes) -> AirPacket:
        """Parse the wire form; PayloadError (with the reason) for anything malformed."""
        size = struct.calcsize(_AIR_HEADER)
        if len(payload) < size + 1 or len(payload) > size + 31:
            raise PayloadError(f"AirPacket: expected {size + 1}-{size + 31} bytes, found {len(payload)}")
        version, channel, rate, address, arrival = struct.unpack_from(_AIR_HEADER, payload)
        if version != AIR_PACKET_VERSION:
            raise PayloadError(f"AirPacket.v: unsupported version {version} (this reader knows {AIR_PACKET_VERSION})")
        if channel > MAX_CHANNEL or rate >= len(DATA_RATES) or address >> 40 or not (
                math.isfinite(arrival) and 0 <= arrival <= MAX_MAGNITUDE):  # sim seconds: an integer step of them
            raise PayloadError(
                f"AirPacket: channel {channel}, data rate index {rate}, address {address:#x} or arrival {arrival} out of range"
            )
        return cls(channel, DATA_RATES[rate], address, arrival, bytes(payload[size:]))


AIR_BURST_VERSION = 1
MAX_BURST = 255


@dataclass(frozen=True)
class AirBurst:
    """The AirPackets one step of the radio side sends on one channel: one bus message instead of one per
    packet (a pose broadcast alone is dozens of deliveries; each message costs both processes far more than
    its bytes).

    Wire form: u8 version 1, u8 count (1-255), then count records of u8 length + that many bytes of an
    AirPacket's wire form.
    """

    packets: tuple[AirPacket, ...]

    def encode(self) -> bytes:
        if not 1 <= len(self.packets) <= MAX_BURST:
            raise ValueError(f"an AirBurst holds 1-{MAX_BURST} packets, not {len(self.packets)}")
        records = [packet.encode() for packet in self.packets]
        return bytes((AIR_BURST_VERSION, len(records))) + b"".join(bytes((len(r),)) + r for r in records)

    @classmethod
    def decode(cls, payload: bytes) -> AirBurst:
        """Parse the wire form; PayloadError (naming the record and the reason) for anything malformed."""
        data = bytes(payload)
        if len(data) < 2:
            raise PayloadError(f"AirBurst: expected a version and a count, found {len(data)} bytes")
        if data[0] != AIR_BURST_VERSION:
            raise PayloadError(f"AirBurst.v: unsupported version {data[0]} (this reader knows {AIR_BURST_VERSION})")
        packets, at = [], 2
        for index in range(data[1]):
            if at >= len(data) or at + 1 + data[at] > len(data):
                raise PayloadError(f"AirBurst.packets[{index}]: cut short at byte {at} of {len(data)}")
            try:
                packets.append(AirPacket.decode(data[at + 1 : at + 1 + data[at]]))
            except PayloadError as exc:
                raise PayloadError(f"AirBurst.packets[{index}]: {exc.reason}") from None
            at += 1 + data[at]
        if not packets or at != len(data):
            raise PayloadError(f"AirBurst: {data[1]} packets announced, {len(data) - at} bytes left over")
        return cls(tuple(packets))


class RadioMedium:
    """The air: registered receivers, the dongles' transmit queues and the packets in flight."""

    def __init__(self, clock: Callable[[], float], config: MockRadioConfig | None = None) -> None:
        self.config = config or MockRadioConfig()
        self._clock = clock
        self._rng = random.Random(self.config.seed)
        self._lock = threading.Lock()
        self._receivers: dict[tuple[int, str], dict[int, Receiver | None]] = {}  # None: a remote drone
        self._conditions: dict[int, LinkConditions] = {}
        self._dongle_conditions: dict[int, LinkConditions] = {}
        self._dongle_rate: dict[int, float] = {}
        self._busy_until: dict[int, float] = {}
        self._in_flight: list[tuple[float, int, Receiver, bytes, _Counters, float]] = []
        self._relay: list[tuple[AirPacket, _Counters, float]] = []
        self._injected = _Counters()  # the links of injected packets count in the radio's process
        self.unroutable = 0  # injected packets for an address no local drone has
        self._seq = itertools.count()

    def register(self, uri: RadioUri | str, receive: Receiver) -> None:
        """Listen on the URI's channel and data rate, at its address and the broadcast address."""
        self._register(uri, receive)

    def _register(self, uri: RadioUri | str, receive: Receiver | None) -> None:
        radio = parse_radio_uri(uri) if isinstance(uri, str) else uri
        if radio.is_broadcast:
            raise InputError(f"{radio} is the broadcast address; a drone needs its own address", where="uri")
        with self._lock:
            on_air = self._receivers.setdefault(radio.air, {})
            if radio.address in on_air:
                raise InputError(f"two drones share {radio} (channel, data rate and address)", where="uri")
            on_air[radio.address] = receive

    def register_remote(self, uri: RadioUri | str) -> None:
        """A drone that lives in another process: its deliveries wait in `take_relayed` instead of a callable."""
        self._register(uri, None)

    def set_conditions(self, address: int, conditions: LinkConditions) -> None:
        """Conditions for deliveries to the drone with this address (overrides its dongle's and the default)."""
        with self._lock:
            self._conditions[address] = conditions

    def set_dongle(
        self, dongle: int, *, packets_per_s: float | None = None, conditions: LinkConditions | None = None
    ) -> None:
        """One dongle's own packet budget and link conditions (a mission's `radios:` entry)."""
        if packets_per_s is not None and not (isinstance(packets_per_s, (int, float)) and packets_per_s > 0):
            raise InputError(f"expected a positive packet rate, found {packets_per_s!r}", where=f"radios[{dongle}].packets_per_s")
        with self._lock:
            if packets_per_s is not None:
                self._dongle_rate[dongle] = float(packets_per_s)
            if conditions is not None:
                self._dongle_conditions[dongle] = conditions

    def transmit(self, radio: RadioUri, raw: bytes, counters: _Counters) -> bool:
        """Put one packet on the air from `radio`'s dongle; False when the dongle's queue is over budget."""
        with self._lock:
            now = self._clock()
            airtime = 1.0 / self._dongle_rate.get(radio.dongle, self.config.packets_per_s[radio.datarate])
            depart = max(now, self._busy_until.get(radio.dongle, now))
            if depart - now > self.config.max_queue_s + 1e-9:  # tolerance: busy_until accumulates air times
                counters.dropped += 1
                return False
            self._busy_until[radio.dongle] = depart + airtime
            counters.sent += 1
            on_air = self._receivers.get(radio.air, {})
            if radio.address == BROADCAST_ADDRESS:
                targets = list(on_air.items())
            else:
                if radio.address not in on_air:
                    counters.lost += 1  # nobody acknowledges: the dongle gives up after its retries
                    return True
                targets = [(radio.address, on_air[radio.address])]
            for address, receive in targets:
                cond = self._conditions.get(address) or self._dongle_conditions.get(radio.dongle, self.config.conditions)
                if self._rng.random() < cond.loss:
                    counters.lost += 1
                    continue
                delay = cond.latency_s + (self._rng.gauss(0.0, cond.jitter_s) if cond.jitter_s > 0 else 0.0)
                arrival = max(depart + airtime + max(delay, 0.0), counters.last_arrival.get(address, now))
                counters.last_arrival[address] = arrival
                if receive is None:
                    self._relay.append((AirPacket(radio.channel, radio.datarate, address, arrival, raw), counters, now))
                else:
                    heapq.heappush(self._in_flight, (arrival, next(self._seq), receive, raw, counters, now))
            return True

    def take_relayed(self) -> list[AirPacket]:
        """The deliveries to remote drones since the last call (to publish on sim/air/<channel>)."""
        with self._lock:
            relay, self._relay = self._relay, []
            for packet, counters, sent_at in relay:
                self._count_delivery(counters, packet.arrival - sent_at)
        return [packet for packet, _, _ in relay]

    def inject(self, packet: AirPacket) -> bool:
        """A delivery decided by a remote radio: hand it to the local drone when sim time passes its arrival."""
        with self._lock:
            receive = self._receivers.get((packet.channel, packet.datarate), {}).get(packet.address)
            if receive is None:
                self.unroutable += 1
                return False
            entry = (packet.arrival, next(self._seq), receive, packet.raw, self._injected, packet.arrival)
            heapq.heappush(self._in_flight, entry)
            return True

    @staticmethod
    def _count_delivery(counters: _Counters, latency: float) -> None:
        counters.delivered += 1
        counters.latency_sum += latency
        counters.latency_max = max(counters.latency_max, latency)

    def deliver_due(self, now: float) -> int:
        """Hand every packet whose arrival time is <= now to its receiver; returns how many."""
        due = []
        with self._lock:
            while self._in_flight and self._in_flight[0][0] <= now:
                arrival, _, receive, raw, counters, sent_at = heapq.heappop(self._in_flight)
                self._count_delivery(counters, arrival - sent_at)
                due.append((receive, raw))
        for receive, raw in due:  # outside the lock: a receiver may transmit in reply
            receive(raw)
        return len(due)


class MockLink(Link):
    """A link opened on a mocked dongle; see RadioMedium for what happens to its packets."""

    def __init__(self, medium: RadioMedium, uri: str) -> None:
        self.uri = uri
        self.radio = parse_radio_uri(uri)
        self._medium = medium
        self._counters = _Counters()
        self._closed = False

    def send(self, packet: CrtpPacket) -> bool:
        if self._closed:
            return False
        return self._medium.transmit(self.radio, packet.to_bytes(), self._counters)

    def stats(self) -> LinkStats:
        with self._medium._lock:  # the world's thread updates deliveries under the same lock
            c = _Counters(**{k: v for k, v in vars(self._counters).items() if k != "last_arrival"})
        return LinkStats(
            uri=self.uri,
            sent=c.sent,
            delivered=c.delivered,
            lost=c.lost,
            dropped=c.dropped,
            latency_mean_s=c.latency_sum / c.delivered if c.delivered else None,
            latency_max_s=c.latency_max if c.delivered else None,
        )

    def close(self) -> None:
        self._closed = True


class MockRadioDriver(RadioDriver):
    """Opens MockLinks on a RadioMedium (radio:// URIs only)."""

    def __init__(self, medium: RadioMedium) -> None:
        self.medium = medium
        self._links: list[MockLink] = []

    def connect(self, uri: str) -> MockLink:
        link = MockLink(self.medium, uri)
        self._links.append(link)
        return link

    def close(self) -> None:
        for link in self._links:
            link.close()
        self._links.clear()
