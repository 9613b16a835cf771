"""What the tracker process puts on the bus for one TrackerOutput (groundstation.processes.tracker._publish)."""

from __future__ import annotations

import numpy as np

from groundstation.bus import keys
from groundstation.bus.payloads import ObstacleTrack, ObstacleTracks
from groundstation.processes.tracker import _publish
from groundstation.tracking.tracker import TrackerOutput

RED = keys.group_obstacle_tracks("red")
POST = ObstacleTrack(id="post", position=[1.0, 2.0], velocity=[0.0, 0.0], covariance=np.eye(4) * 1e-4, radius=0.3)


class _Bus:
    """Records the keys put (publish) and the keys offered to whoever listens (publish_if_heard)."""

    def __init__(self) -> None:
        self.put: list[str] = []
        self.if_heard: list[str] = []

    def publish(self, key: str, payload: object) -> None:
        self.put.append(key)

    def publish_if_heard(self, key: str, payload: object) -> None:
        self.if_heard.append(key)


def _frame(frame: int, *posts: ObstacleTrack) -> TrackerOutput:
    tracks = ObstacleTracks(stamp_s=frame / 120, frame_id=frame, tracks=posts)
    return TrackerOutput(tracks={keys.OBSTACLE_TRACKS: tracks, RED: tracks})


def _run(frames: list[TrackerOutput], quiet: set[str] | None) -> _Bus:
    bus = _Bus()
    for output in frames:
        _publish(bus, output, quiet)  # type: ignore[arg-type]
    return bus


def test_realtime_sends_an_empty_group_list_once_and_every_non_empty_one():
    frames = [_frame(0), _frame(1), _frame(2, POST), _frame(3, POST), _frame(4), _frame(5)]
    bus = _run(frames, quiet=set())
    assert bus.put == [RED, RED, RED, RED]  # frame 0 (empty, first), 2, 3 (the post), 4 (empty again)
    assert bus.if_heard == [keys.OBSTACLE_TRACKS] * 6  # every group's list only for whoever listens


def test_lockstep_sends_every_group_list():
    bus = _run([_frame(0), _frame(1), _frame(2, POST)], quiet=None)
    assert bus.put == [RED, RED, RED]
