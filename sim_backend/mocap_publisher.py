"""Puts motion-capture frames on the zenoh bus (key "mocap/frame", payload v1 of drivers.mocap_frame).

The session comes from `groundstation.bus.session.open_session`; the caller owns
it. Congestion control DROP by default: a stale pose is worth less than a stalled
sim. BLOCK (block=True) delivers every frame, for tests and recordings.
"""

from __future__ import annotations

import zenoh

from drivers.mocap_frame import MocapFrame, encode_frame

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
        return bool(self._publisher.matching_status)

    def publish(self, frame: MocapFrame) -> None:
        self._publisher.put(encode_frame(frame))
        self.published += 1

    def close(self) -> None:
        self._publisher.undeclare()
