"""Scaffolding shared by every runtime process: CLI option types, logging, signals, the bus session.

A process is a thin shell (docs/runtime.md):

    def run(options: MyOptions) -> int:
        with ProcessRuntime("tracker", options.bus, log_level=options.log_level) as rt:
            sub = subscribe(rt.session, keys.MOCAP_FRAME, MocapFrame, on_frame)   # subscribe first,
            rt.announce()                                                        # then hold gs/alive/tracker
            while not rt.stopping:
                rt.wait(0.1)                                                     # or pop a work queue
        return 0

`ProcessRuntime` sets up logging (stderr, one line per record), turns the first
SIGTERM / SIGINT into `rt.stopping` (a second one exits at once with code 130),
opens the zenoh session with `groundstation.bus.session.open_session`, and on
exit undeclares the process's liveliness token `gs/alive/<name>` and closes the
session without raising. A clean stop returns normally: no traceback.

The typer side shares the bus options as `Annotated` aliases:

    def tracker(mission: str, connect: ConnectOpt = None, listen: ListenOpt = None,
                zenoh_config: ZenohConfigOpt = None, log_level: LogLevelOpt = "info") -> None:
        bus = BusOptions.from_cli(connect, listen, zenoh_config)
"""

from __future__ import annotations

import logging
import os
import signal
import sys
import threading
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from types import FrameType
from typing import Annotated, Optional

import typer
import zenoh

from groundstation.bus import keys
from groundstation.bus.codec import Payload
from groundstation.bus.qos import qos
from groundstation.bus.session import close_quietly, open_session
from groundstation.errors import InputError

LOG_LEVELS = ("debug", "info", "warning", "error")

ConnectOpt = Annotated[Optional[list[str]], typer.Option(
    "--connect", metavar="ENDPOINT", help="zenoh endpoint to join, e.g. tcp/127.0.0.1:7447 (repeatable)")]
ListenOpt = Annotated[Optional[list[str]], typer.Option(
    "--listen", metavar="ENDPOINT", help="zenoh endpoint to listen on (repeatable; default tcp/127.0.0.1:0)")]
ZenohConfigOpt = Annotated[Optional[str], typer.Option(
    "--zenoh-config", metavar="FILE", help="a zenoh JSON5 config file instead of the loopback default")]
LogLevelOpt = Annotated[str, typer.Option("--log-level", help="debug, info, warning or error")]
LockstepOpt = Annotated[Optional[bool], typer.Option(
    "--lockstep/--realtime", help="clock mode (default: the mission's clock.mode)")]


@dataclass(frozen=True)
class BusOptions:
    """How a process joins the bus: zenoh endpoints, or a config file; lease_ms shortens the link lease."""

    connect: tuple[str, ...] = ()
    listen: tuple[str, ...] = ()
    zenoh_config: str | None = None
    lease_ms: int | None = None

    @classmethod
    def from_cli(cls, connect: Sequence[str] | None, listen: Sequence[str] | None, zenoh_config: str | None,
                 lease_ms: int | None = None) -> BusOptions:
        return cls(tuple(connect or ()), tuple(listen or ()), zenoh_config, lease_ms)

    def open(self) -> zenoh.Session:
        return open_session(self.listen, self.connect, config_file=self.zenoh_config, lease_ms=self.lease_ms)


def check_log_level(level: str) -> int:
    """The logging level for a --log-level value; InputError naming the option otherwise."""
    if level.lower() not in LOG_LEVELS:
        raise InputError(f"expected one of {', '.join(LOG_LEVELS)}, found {level!r}", where="--log-level")
    return getattr(logging, level.upper())


def setup_logging(level: str = "info") -> None:
    """One line per record on stderr: time, logger, level, message."""
    logging.basicConfig(level=check_log_level(level), stream=sys.stderr, force=True,
                        format="%(asctime)s.%(msecs)03d %(name)s %(levelname)s %(message)s", datefmt="%H:%M:%S")


def resolve_lockstep(flag: bool | None, mission_mode: str) -> bool:
    """--lockstep / --realtime if given, else the mission's clock.mode."""
    return mission_mode == "lockstep" if flag is None else flag


class ProcessRuntime:
    """Logging, signal handling, the session and the process's liveliness token, as a context manager.

    `name` is the process name in logs and in its token gs/alive/<name> (keys.process_alive).
    """

    def __init__(self, name: str, bus: BusOptions, *, log_level: str = "info") -> None:
        self.name = keys.check_name(name, "process")
        self.bus = bus
        self.log_level = log_level
        self.log = logging.getLogger(f"gs.{name}")
        self._stop = threading.Event()
        self._signals = 0
        self._previous: dict[int, object] = {}
        self._token: zenoh.LivelinessToken | None = None
        self._cleanups: list[Callable[[], None]] = []
        self.session: zenoh.Session | None = None

    # -- lifecycle --------------------------------------------------------------------------------
    def __enter__(self) -> ProcessRuntime:
        setup_logging(self.log_level)
        if threading.current_thread() is threading.main_thread():
            for sig in (signal.SIGTERM, signal.SIGINT):
                self._previous[sig] = signal.signal(sig, self._on_signal)
        self.session = self.bus.open()
        return self

    def __exit__(self, *exc: object) -> None:
        for cleanup in reversed(self._cleanups):
            try:
                cleanup()
            except Exception:  # one failed cleanup must not keep the others (and the session close) from running
                self.log.exception("cleanup failed")
        if self._token is not None:
            try:
                self._token.undeclare()
            except Exception:  # the session may already be gone after a frozen peer
                pass
        if self.session is not None:
            close_quietly(self.session)
        for sig, handler in self._previous.items():
            signal.signal(sig, handler)  # type: ignore[arg-type]
        self.log.info("stopped")

    def _on_signal(self, signum: int, frame: FrameType | None) -> None:
        self._signals += 1
        if self._signals > 1:
            os._exit(130)  # a second Ctrl-C / SIGTERM: the operator wants out now
        self.log.info("stopping on %s", signal.Signals(signum).name)
        self._stop.set()

    def announce(self) -> None:
        """Declare gs/alive/<name>: call once subscriptions are in place, so peers that see it can rely on them."""
        assert self.session is not None, "announce() inside the with block"
        self._token = self.session.liveliness().declare_token(keys.process_alive(self.name))

    def on_exit(self, cleanup: Callable[[], None]) -> None:
        """Run `cleanup()` when the process stops (last registered, first run), before the session closes."""
        self._cleanups.append(cleanup)

    # -- stopping ---------------------------------------------------------------------------------
    @property
    def stopping(self) -> bool:
        return self._stop.is_set()

    def stop(self) -> None:
        """Ask the main loop to finish (as SIGTERM does)."""
        self._stop.set()

    def wait(self, timeout: float) -> bool:
        """Wait up to `timeout` s for a stop request; True when stopping."""
        return self._stop.wait(timeout)


class Publishers:
    """One zenoh publisher per key, declared on first use with that key's QoS (groundstation.bus.qos).

    Messages put through one Publishers (one session) keep their order per priority,
    which the lockstep protocol relies on (radio/ack after the tick's sim/air packets).
    Closing the session undeclares them (undeclaring first races the data still in flight).
    """

    def __init__(self, session: zenoh.Session, *, lockstep: bool) -> None:
        self.session = session
        self.lockstep = lockstep
        self._publishers: dict[str, zenoh.Publisher] = {}
        self._lock = threading.Lock()

    def _publisher(self, key: str) -> zenoh.Publisher:
        publisher = self._publishers.get(key)
        if publisher is None:
            with self._lock:
                publisher = self._publishers.get(key)
                if publisher is None:
                    publisher = self.session.declare_publisher(key, **qos(key, lockstep=self.lockstep).kwargs())
                    self._publishers[key] = publisher
        return publisher

    def put(self, key: str, data: bytes) -> None:
        self._publisher(key).put(data)

    def publish(self, key: str, payload: Payload) -> None:
        self.put(key, payload.encode())

    def publish_if_heard(self, key: str, payload: Payload) -> None:
        """Publish only while a subscriber matches `key`: for keys kept for outside tools (a put nobody
        hears goes nowhere anyway, and encoding it would cost as much as the data everyone reads)."""
        publisher = self._publisher(key)
        if publisher.matching_status.matching:
            publisher.put(payload.encode())


def dropped_total(*subscriptions: object) -> int:
    """Malformed payloads dropped by groundstation.bus.subscriber subscriptions, summed over their keys."""
    return sum(sum(sub.dropped.values()) for sub in subscriptions if sub is not None)  # type: ignore[attr-defined]
