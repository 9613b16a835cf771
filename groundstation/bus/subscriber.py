"""Subscribing without ever crashing: decode, drop and count malformed payloads, keep zenoh's thread safe.

    sub = subscribe(session, keys.ALL_STATES, DroneState, lambda key, state: latest.update({state.drone: state}))
    ...
    sub.dropped          # {"swarm/cf3/state": 2}: malformed or wrong-version payloads, per key
    sub.undeclare()

    sub, newest = subscribe_latest(session, keys.STATES, DroneStates)   # keeps bytes, decodes when asked
    snapshot = newest.latest().get(keys.STATES)                           # None until one arrived

The first bad payload on each key is logged once (logging, "groundstation.bus");
later ones are only counted. A handler that finds a well-formed payload it cannot
use (a pattern that cannot be built) raises PayloadError: the payload is dropped,
counted and logged the same way. Any other exception raised by the handler is caught,
counted in `handler_errors` and logged once per key with its traceback, because
an exception escaping a zenoh callback is lost on zenoh's thread.
"""

from __future__ import annotations

import logging
import threading
from collections.abc import Callable
from typing import Generic, TypeVar

import zenoh

from groundstation.bus.codec import Payload, PayloadError

log = logging.getLogger("groundstation.bus")

P = TypeVar("P", bound=Payload)


class DecodingSubscriber(Generic[P]):
    """The callable to hand to session.declare_subscriber: decodes each sample as `payload_type`.

    on_payload(key, payload) runs on zenoh's thread; keep it short (store, notify).
    """

    def __init__(self, payload_type: type[P], on_payload: Callable[[str, P], None], *,
                 logger: logging.Logger = log) -> None:
        self.payload_type = payload_type
        self.on_payload = on_payload
        self.logger = logger
        self.received: dict[str, int] = {}
        self.dropped: dict[str, int] = {}
        self.handler_errors: dict[str, int] = {}
        self._lock = threading.Lock()
        self._processed = threading.Condition(self._lock)

    def __call__(self, sample: zenoh.Sample) -> None:
        try:
            self._handle(sample)
        finally:
            with self._processed:
                self._processed.notify_all()

    def _handle(self, sample: zenoh.Sample) -> None:
        key = "?"
        try:
            key = str(sample.key_expr)
            if sample.kind != zenoh.SampleKind.PUT:
                return  # a DELETE carries no payload
            self._take(key, sample.payload.to_bytes())
        except Exception:  # nothing may escape into zenoh's thread
            if self._count(self.handler_errors, key) == 1:
                self.logger.exception("handler for %s on %s failed (further failures on this key are only counted)",
                                      self.payload_type.__name__, key)

    def _take(self, key: str, data: bytes) -> None:
        """One PUT's bytes: decoded, counted and handed to on_payload (or dropped)."""
        payload = self._decode(key, data)
        if payload is None:
            return
        self._count(self.received, key)
        try:
            self.on_payload(key, payload)
        except PayloadError as exc:  # the handler refused it
            self._drop(key, exc)

    def _decode(self, key: str, data: bytes) -> P | None:
        """The payload, or None after counting (and, the first time on this key, logging) why it is malformed."""
        try:
            return self.payload_type.decode(data)
        except PayloadError as exc:
            self._drop(key, exc)
            return None

    def _drop(self, key: str, exc: PayloadError) -> None:
        if self._count(self.dropped, key) == 1:
            self.logger.warning("dropping malformed %s on %s: %s (further ones on this key are only counted)",
                                self.payload_type.__name__, key, exc.reason)

    def _count(self, table: dict[str, int], key: str) -> int:
        with self._lock:
            table[key] = n = table.get(key, 0) + 1
        return n

    def counts(self) -> dict[str, dict[str, int]]:
        """A snapshot {"received": {...}, "dropped": {...}, "handler_errors": {...}} keyed by key expression."""
        with self._lock:
            return self._snapshot()

    def _snapshot(self) -> dict[str, dict[str, int]]:
        return {"received": dict(self.received), "dropped": dict(self.dropped),
                "handler_errors": dict(self.handler_errors)}

    def wait_for(self, predicate: Callable[[dict[str, dict[str, int]]], bool], timeout: float) -> bool:
        """Block until predicate(counts()) holds after a sample was fully handled, or `timeout` s pass."""
        with self._processed:
            return self._processed.wait_for(lambda: predicate(self._snapshot()), timeout)


class LatestSubscriber(DecodingSubscriber[P]):
    """Keeps only the newest sample's bytes per key and decodes on demand (`latest()`), once per sample.

    For a reader that needs the newest value at its own pace (a planner at 10 Hz reading 120 Hz
    snapshots): decoding every sample on arrival would spend its time on values it never uses.
    on_arrival(key) runs on zenoh's thread for every sample (to wake a waiting reader). A malformed
    payload is counted and logged when `latest()` meets it; the key keeps its last good value.
    `received` counts samples that arrived. keep: how many unread samples a key holds (the newest ones), for a
    reader that must see each of the last few (`news()`).
    """

    def __init__(self, payload_type: type[P], on_arrival: Callable[[str], None] | None = None, *,
                 logger: logging.Logger = log, keep: int = 1) -> None:
        super().__init__(payload_type, lambda key, payload: None, logger=logger)
        self.on_arrival = on_arrival
        self.keep = keep
        self._unread: dict[str, list[bytes]] = {}
        self._decoded: dict[str, P] = {}

    def _take(self, key: str, data: bytes) -> None:
        with self._lock:
            unread = self._unread.setdefault(key, [])
            unread.append(data)
            del unread[:-self.keep]
            self.received[key] = self.received.get(key, 0) + 1
        if self.on_arrival is not None:
            self.on_arrival(key)

    def arrivals(self, key: str) -> int:
        """Samples that arrived on `key` so far."""
        with self._lock:
            return self.received.get(key, 0)

    def latest(self, wanted: Callable[[str], bool] | None = None) -> dict[str, P]:
        """key -> the newest well-formed payload heard on it (decoding what arrived since the last call).

        With `wanted`, only keys it accepts are decoded and returned; what arrived on the others since the
        last call is dropped undecoded (a worker's own plans, echoed back by its group's subscription)."""
        self.news(wanted)
        if wanted is None:
            return dict(self._decoded)
        return {key: payload for key, payload in self._decoded.items() if wanted(key)}

    def news(self, wanted: Callable[[str], bool] | None = None) -> dict[str, list[P]]:
        """key -> the well-formed payloads that arrived since the last call (at most `keep`, oldest first), decoded
        now; `wanted` as for `latest()`."""
        with self._lock:
            unread, self._unread = self._unread, {}
        out: dict[str, list[P]] = {}
        for key, datas in unread.items():
            if wanted is not None and not wanted(key):
                continue
            for data in datas:
                payload = self._decode(key, data)
                if payload is not None:
                    self._decoded[key] = payload
                    out.setdefault(key, []).append(payload)
        return out


class Subscription(Generic[P]):
    """A declared zenoh subscriber and its DecodingSubscriber (counters as attributes)."""

    def __init__(self, subscriber: zenoh.Subscriber, decoder: DecodingSubscriber[P]) -> None:
        self.subscriber = subscriber
        self.decoder = decoder

    @property
    def received(self) -> dict[str, int]:
        return self.decoder.counts()["received"]

    @property
    def dropped(self) -> dict[str, int]:
        return self.decoder.counts()["dropped"]

    @property
    def handler_errors(self) -> dict[str, int]:
        return self.decoder.counts()["handler_errors"]

    def wait_for(self, predicate: Callable[[dict[str, dict[str, int]]], bool], timeout: float) -> bool:
        return self.decoder.wait_for(predicate, timeout)

    def undeclare(self) -> None:
        self.subscriber.undeclare()


def subscribe_latest(session: zenoh.Session, key_expr: str, payload_type: type[P],
                     on_arrival: Callable[[str], None] | None = None, *, logger: logging.Logger = log,
                     direct: bool = False, keep: int = 1) -> tuple[Subscription[P], LatestSubscriber[P]]:
    """A subscriber keeping the newest sample per key (the newest `keep`), decoded when asked: (subscription, its
    LatestSubscriber). direct as for `subscribe` (the order of arrival across direct subscribers)."""
    decoder = LatestSubscriber(payload_type, on_arrival, logger=logger, keep=keep)
    handler = zenoh.handlers.Callback(decoder, indirect=False) if direct else decoder
    return Subscription(session.declare_subscriber(key_expr, handler), decoder), decoder


def subscribe(session: zenoh.Session, key_expr: str, payload_type: type[P], on_payload: Callable[[str, P], None], *,
              logger: logging.Logger = log, direct: bool = False) -> Subscription[P]:
    """Declare a subscriber on `key_expr` whose samples reach on_payload(key, payload) decoded, or are dropped.

    zenoh-python runs each subscriber's callback in a Python thread of its own, so two
    subscribers of one process may see a peer's messages in another order than it sent
    them. direct=True runs on_payload on zenoh's network thread instead, in arrival order
    across every direct subscriber (what the lockstep ack-after-air rule needs); keep
    such a handler short and never let it block.
    """
    decoder = DecodingSubscriber(payload_type, on_payload, logger=logger)
    handler = zenoh.handlers.Callback(decoder, indirect=False) if direct else decoder
    return Subscription(session.declare_subscriber(key_expr, handler), decoder)


class LivelinessWatcher:
    """Who holds a liveliness token under `key_expr` (e.g. keys.ALL_ALIVE), kept current by zenoh.

    on_change(key, alive) is called for each token that appears (also those that
    existed before the watcher: history) or disappears; `alive` is the current set.
    """

    def __init__(self, session: zenoh.Session, key_expr: str,
                 on_change: Callable[[str, bool], None] | None = None, *, logger: logging.Logger = log) -> None:
        self.on_change = on_change
        self.logger = logger
        self._alive: set[str] = set()
        self._lock = threading.Lock()
        self._changed = threading.Condition(self._lock)
        self._subscriber = session.liveliness().declare_subscriber(key_expr, self._on_sample, history=True)

    def _on_sample(self, sample: zenoh.Sample) -> None:
        try:
            key, up = str(sample.key_expr), sample.kind == zenoh.SampleKind.PUT
            with self._changed:
                (self._alive.add if up else self._alive.discard)(key)
                self._changed.notify_all()
            if self.on_change is not None:
                self.on_change(key, up)
        except Exception:  # nothing may escape into zenoh's thread
            self.logger.exception("liveliness handler failed")

    @property
    def alive(self) -> frozenset[str]:
        with self._lock:
            return frozenset(self._alive)

    def wait_for(self, predicate: Callable[[frozenset[str]], bool], timeout: float) -> bool:
        """Block until predicate(alive keys) holds or `timeout` s pass; returns whether it holds."""
        with self._changed:
            return self._changed.wait_for(lambda: predicate(frozenset(self._alive)), timeout)

    def undeclare(self) -> None:
        self._subscriber.undeclare()
