"""Now on another process's clock, from the newest time heard from it plus the wall time since.

In wall-clock mode the sim (or a motion-capture system) stamps frames, states and obstacle tracks on its
own clock, which starts at 0 when the sim starts, while the sequencer and the workers run on Unix time.
A process that ages those stamps (the radio manager timing its packets, a worker predicting a state to
the moment it plans) needs "now" on the stamping clock: the newest stamp heard, advanced by the wall
time since it was heard.
"""

from __future__ import annotations

import time
from collections.abc import Callable


class ClockEstimate:
    """heard(t) for every stamp t heard (any order); now() = the newest t + the wall time since it was heard.

    now() never goes backwards: when the source falls behind wall time, the estimate waits for it to catch up.
    Before anything is heard, now() is 0.
    """

    def __init__(self, wall: Callable[[], float] = time.monotonic) -> None:
        self._wall = wall
        self._ref: tuple[float, float] | None = None  # (newest stamp, wall time when it was heard)
        self._last = 0.0

    def heard(self, t: float) -> None:
        if self._ref is None or t >= self._ref[0]:
            self._ref = (t, self._wall())

    def ahead_s(self, t: float) -> float | None:
        """How far stamp t is ahead of the estimate now, s (None before anything is heard)."""
        return None if self._ref is None else t - self.at(self._wall())

    def at(self, wall_s: float) -> float:
        """The source's time at wall time wall_s (on this estimate's wall clock), from the newest stamp heard
        (0 before anything is heard); unlike now(), free to go backwards."""
        if self._ref is None:
            return 0.0
        t, wall = self._ref
        return t + (wall_s - wall)

    def now(self) -> float:
        if self._ref is None:
            return 0.0
        self._last = max(self._last, self.at(self._wall()))
        return self._last
