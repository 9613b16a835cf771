"""When a phase ends: the mission's triggers as a pure state machine fed with (time, coverage).

    watch = PhaseWatch(phase, started_s=12.0, path_end_s=None)
    end = watch.update(t_s, coverage, operator=False)    # None while the phase goes on, else a PhaseEnd

Triggers (docs/missions.md): converged (coverage >= threshold held for hold_s), timeout (after_s),
waypoint (the moving pattern reached the end of its path), operator (`gs advance`); and the phase's
safety cap timeout_s whatever the trigger. A phase "converged" when its coverage has been at or above
the threshold for hold_s when it ends; phases whose trigger is not `converged` use the default
threshold 0.9 and no hold, so their summary still says whether the swarm formed the pattern.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Literal

from groundstation.mission import ConvergedTrigger, Phase, TimeoutTrigger, WaypointTrigger

DEFAULT_THRESHOLD = ConvergedTrigger(type="converged").coverage  # 0.9

EndReason = Literal["converged", "timeout", "waypoint", "operator", "cap"]


@dataclass(frozen=True)
class PhaseEnd:
    """Why and when a phase ended; converged: coverage held at or above the threshold for the hold time."""

    reason: EndReason
    t_s: float
    converged: bool

    @property
    def by_trigger(self) -> bool:
        """False when the safety cap (timeout_s) ended the phase before its own trigger did."""
        return self.reason != "cap"


class PhaseWatch:
    """Tracks one phase's trigger; feed it in time order."""

    def __init__(self, phase: Phase, started_s: float, path_end_s: float | None = None) -> None:
        self.phase = phase
        self.started_s = started_s
        self.path_end_s = path_end_s
        trigger = phase.trigger
        if isinstance(trigger, ConvergedTrigger):
            self.threshold, self.hold_s = trigger.coverage, trigger.hold_s
        else:
            self.threshold, self.hold_s = DEFAULT_THRESHOLD, 0.0
        self.above_since: float | None = None
        self.ended: PhaseEnd | None = None

    def held(self, t_s: float) -> bool:
        """Coverage has been at or above the threshold for at least hold_s at t_s."""
        return self.above_since is not None and t_s - self.above_since >= self.hold_s - 1e-9

    def update(self, t_s: float, coverage: float | None, *, operator: bool = False) -> PhaseEnd | None:
        """The PhaseEnd once the phase is over (then always the same one), else None.

        coverage: the phase's coverage now (None when it cannot be measured, e.g. no drone in the swarm).
        operator: the operator asked to advance (gs advance); it ends only an operator-triggered phase.
        """
        if self.ended is not None:
            return self.ended
        if coverage is not None and coverage >= self.threshold:
            if self.above_since is None:
                self.above_since = t_s
        else:
            self.above_since = None
        reason = self._reason(t_s, operator)
        if reason is not None:
            self.ended = PhaseEnd(reason=reason, t_s=t_s, converged=self.held(t_s))
        return self.ended

    def _reason(self, t_s: float, operator: bool) -> EndReason | None:
        elapsed = t_s - self.started_s
        trigger = self.phase.trigger
        if isinstance(trigger, ConvergedTrigger) and self.held(t_s):
            return "converged"
        if isinstance(trigger, TimeoutTrigger) and elapsed >= trigger.after_s - 1e-9:
            return "timeout"
        if isinstance(trigger, WaypointTrigger) and self.path_end_s is not None and t_s >= self.path_end_s - 1e-9:
            return "waypoint"
        if trigger.type == "operator" and operator:
            return "operator"
        if self.phase.timeout_s is not None and elapsed >= self.phase.timeout_s - 1e-9:
            return "cap"
        return None
