"""One clock for the dashboard's timeline: in wall-clock runs, the Unix-time stamps put on the sim's clock.

In lockstep every payload is stamped on the sim's clock. In wall-clock mode the sim, the tracker and the radio
manager stamp on the sim's (motion capture's) clock, which starts at 0 when the sim starts, while the sequencer
and the workers stamp on Unix time (plans, setpoints, patterns and their start, phases, the status, the
sequencer's events). Rerun keeps one type per timeline: a duration timeline that is also given timestamps is
malformed, and a pattern stamped on one clock is never "in force" at a frame stamped on the other. So the
recorder puts every stamp on the sim's clock: a drone state heard at Unix time u with stamp t says the sim's
clock read t at u (less the tracker's few milliseconds), and a Unix stamp s is placed at t + (s - u) with the
newest such pair (runtime.clock_estimate.ClockEstimate, on Unix time).
"""

from __future__ import annotations

import time
from collections.abc import Callable
from dataclasses import replace
from typing import Any

from groundstation.runtime.clock_estimate import ClockEstimate

UNIX_TIME_S = 1e9  # a stamp this large is Unix time (the sequencer's and the workers' in wall-clock mode)


class MissionClock:
    """heard(t) for the drone states as they arrive; to_mission(s) and place(kind, payload) for the rest."""

    def __init__(self, unix: Callable[[], float] = time.time) -> None:
        self._sim = ClockEstimate(unix)  # the sim's clock against Unix time, from the states heard

    def heard(self, stamp_s: float) -> None:
        """A drone state's stamp (the sim's clock), heard now."""
        self._sim.heard(stamp_s)

    def to_mission(self, t_s: float) -> float:
        """t_s on the sim's clock: as it is when it already is; a Unix time placed by the newest state heard
        (0, the sim clock's start, before any was heard)."""
        return t_s if t_s < UNIX_TIME_S else self._sim.at(t_s)

    def place(self, kind: str, payload: Any) -> Any:
        """The payload of a recorder kind with its stamps on the sim's clock (the same object when they are)."""
        if kind in ("plan", "setpoint", "status", "event") and payload.stamp_s >= UNIX_TIME_S:
            return replace(payload, stamp_s=self.to_mission(payload.stamp_s))
        if kind == "phase" and payload.started_s >= UNIX_TIME_S:
            return replace(payload, started_s=self.to_mission(payload.started_s))
        if kind == "pattern" and payload.stamp_s >= UNIX_TIME_S:
            groups = {name: replace(g, start_s=self.to_mission(g.start_s)) for name, g in payload.groups.items()}
            return replace(payload, stamp_s=self.to_mission(payload.stamp_s), groups=groups)
        return payload
