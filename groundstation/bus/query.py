"""Request/reply over zenoh queryables with versioned payloads (gs/cmd/*, gs/assign/<worker>, ...).

Serving side:

    def kill(key: str, request: KillCommand) -> CommandReply: ...
    qbl = serve(session, keys.CMD_KILL, KillCommand, kill)

A request that does not decode gets an error reply naming the field, a
handler that raises gets an error reply too (and is logged once per key);
nothing escapes into zenoh's thread. Calling side:

    answers = call(session, keys.CMD_KILL, KillCommand(drones=("cf7",)), CommandReply, timeout=2.0)
    # [] when nobody serves the key; each Answer has .key and either .reply or .error
"""

from __future__ import annotations

import logging
import threading
import traceback
from collections.abc import Callable
from dataclasses import dataclass
from typing import Generic, TypeVar

import zenoh

from groundstation.bus.codec import Payload, PayloadError

log = logging.getLogger("groundstation.bus")


def reply_within(timeout: float) -> float:
    """How long a server may take over a query its caller waits `timeout` s for: the reply, a refusal included,
    must reach the caller before it gives up (the rest is for the round trip and a session still joining)."""
    return max(0.05, timeout - min(1.0, timeout / 2))

Q = TypeVar("Q", bound=Payload)
R = TypeVar("R", bound=Payload)
MAX_ERROR_CHARS = 500  # of an error reply kept for the caller (it ends in a message on a terminal)


class _Server(Generic[Q]):
    def __init__(self, key_expr: str, request_type: type[Q] | None, handler: Callable[[str, Q | None], Payload],
                 logger: logging.Logger) -> None:
        self.key_expr, self.request_type, self.handler, self.logger = key_expr, request_type, handler, logger
        self._failed: set[str] = set()
        self._lock = threading.Lock()

    def __call__(self, query: zenoh.Query) -> None:
        try:
            key = str(query.key_expr)
            payload = query.payload.to_bytes() if query.payload is not None else None
            reply, error = self._answer(key, payload)
            if reply is not None:
                # a reply needs a concrete key: ours, unless we serve a wildcard (then the one asked for)
                query.reply(self.key_expr if "*" not in self.key_expr else key, reply)
            else:
                query.reply_err(error.encode())
        except Exception as exc:  # nothing may escape into zenoh's thread (the query may be finalised already)
            self.logger.error("queryable %s could not reply: %s: %s", self.key_expr, type(exc).__name__, exc)

    def _answer(self, key: str, payload: bytes | None) -> tuple[bytes | None, str]:
        """(reply bytes, "") or (None, error).

        A failure is logged as text, not with exc_info: a log handler that kept the traceback would keep the
        calling frame, and with it the query, alive, and zenoh finalises a query (ends the caller's get) only
        when the query is dropped.
        """
        request = None
        if self.request_type is not None:
            if payload is None:
                return None, f"{self.request_type.__name__}: the query carries no payload"
            try:
                request = self.request_type.decode(payload)
            except PayloadError as exc:
                return None, exc.reason
        try:
            return self.handler(key, request).encode(), ""
        except Exception as exc:
            with self._lock:
                first = key not in self._failed
                self._failed.add(key)
            if first:
                self.logger.error("queryable %s failed on %s (further failures are not logged):\n%s",
                                  self.key_expr, key, traceback.format_exc())
            return None, f"internal error: {type(exc).__name__}: {exc}"


def serve(session: zenoh.Session, key_expr: str, request_type: type[Q] | None,
          handler: Callable[[str, Q | None], Payload], *, logger: logging.Logger = log) -> zenoh.Queryable:
    """Declare a queryable: each query's payload is decoded as `request_type` (None: no payload expected),
    handler(key, request) returns the reply payload."""
    return session.declare_queryable(key_expr, _Server(key_expr, request_type, handler, logger))


@dataclass(frozen=True)
class Answer(Generic[R]):
    """One reply to a `call`: `reply` when it decoded, else `error` (an error reply or a malformed one)."""

    key: str
    reply: R | None
    error: str | None


def call(session: zenoh.Session, selector: str, request: Payload | None, reply_type: type[R], *,
         timeout: float = 2.0) -> list[Answer[R]]:
    """Query `selector` with `request` and collect every answer within `timeout` s ([] if nobody serves it)."""
    payload = request.encode() if request is not None else None
    answers: list[Answer[R]] = []
    for reply in session.get(selector, payload=payload, timeout=timeout):
        if reply.ok is not None:
            sample = reply.ok
            try:
                answers.append(Answer(str(sample.key_expr), reply_type.decode(sample.payload.to_bytes()), None))
            except PayloadError as exc:
                answers.append(Answer(str(sample.key_expr), None, f"malformed reply: {exc.reason}"))
        else:
            # bytes.decode, not to_string: an error reply that is not UTF-8 raised out of zenoh's to_string
            message = reply.err.payload.to_bytes().decode("utf-8", errors="replace")
            answers.append(Answer(selector, None, message[:MAX_ERROR_CHARS]))
    return answers
