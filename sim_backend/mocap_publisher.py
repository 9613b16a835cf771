"""Puts motion-capture frames on the zenoh bus (key "mocap/frame", payload v1: drivers.mocap_frame).

The session comes from `groundstation.bus.session.open_session`; the caller owns
it. Congestion control DROP by default: a stale pose is worth less than a stalled
sim. BLOCK (block=True) delivers every frame, for tests and recordings.
"""

from __future__ import annotations

import threading

import zenoh

from drivers.mocap_frame import MocapFrame

MOCAP_KEY = "mocap/frame"


class MocapPublisher:
    """One zenoh publisher of encoded MocapFrames."""

    def __init__(self, session: zenoh.Session, key: str = MOCAP_KEY, *, block: bool = False) -> None:
        self.key = key
        self.published = 0
        self._publisher = session.declare_publisher(
            key,
            encoding=zenoh.Encoding.APPLICATION_JSON,
            congestion_control=zenoh.CongestionControl.BLOCK if block else zenoh.CongestionControl.DROP,
            express=True,  # one frame per message, no batching delay
        )

    @property
    def has_subscribers(self) -> bool:
        """Whether any subscriber on the network matches the key."""
        return self._publisher.matching_status.matching

    def wait_for_subscribers(self, timeout: float) -> bool:
        """Block until a matching subscriber is known (True) or `timeout` seconds pass (False)."""
        matched = threading.Event()
        listener = self._publisher.declare_matching_listener(lambda status: matched.set() if status.matching else None)
        try:
            return self.has_subscribers or matched.wait(timeout)
        finally:
            listener.undeclare()

    def publish(self, frame: MocapFrame) -> None:
        self._publisher.put(frame.encode())
        self.published += 1

    def close(self) -> None:
        self._publisher.undeclare()
