"""Workers planning under the mission's rate: the sign that a wall-clock run's machine cannot keep up.

In lockstep the clock waits for every worker, so a slow machine only makes the mission take longer. In
wall-clock mode the drones fly on meanwhile: measured on a 2-core VM whose host took 16-20 % of its CPU,
the planners fell to 6.7-7.4 Hz and drones came within contact distance (docs/results.md, session 12).
The sequencer tells the operator once per worker when that starts (event `planner_slow`) and logs when
it ends, so that a run's figures are not trusted, nor its drones flown on, without knowing.
"""

from __future__ import annotations

from typing import Literal

MIN_CYCLES = 5  # a worker's first reports measure its rate over a cycle or two: too few to tell
SLOW_FRACTION = 0.9  # a worker under 90 % of the mission's rate is slow
RECOVERED_FRACTION = 0.97  # and has recovered at 97 %: a rate hovering at the threshold does not flap


class SlowPlanners:
    """Follows each worker's reported rate against `target_hz`; reports changes of its slow / on-time state.

    A rate counts once the worker has planned `min_cycles` cycles (it measures its rate over its last cycles,
    up to 20: at 1.3 Hz, what a starved run gave, 5 cycles are 4 s).
    """

    def __init__(self, target_hz: float, min_cycles: int = MIN_CYCLES) -> None:
        if not target_hz > 0:
            raise ValueError(f"target_hz must be positive, found {target_hz}")
        self.target_hz = target_hz
        self.min_cycles = min_cycles
        self.slow: set[str] = set()

    def update(self, worker: str, planner_hz: float, cycle: int) -> Literal["slow", "recovered"] | None:
        """"slow" when the worker first falls under SLOW_FRACTION of the target, "recovered" when it is back at
        RECOVERED_FRACTION, None otherwise (no change, or too few cycles to tell)."""
        if cycle < self.min_cycles:
            return None
        if worker not in self.slow and planner_hz < SLOW_FRACTION * self.target_hz:
            self.slow.add(worker)
            return "slow"
        if worker in self.slow and planner_hz >= RECOVERED_FRACTION * self.target_hz:
            self.slow.discard(worker)
            return "recovered"
        return None
