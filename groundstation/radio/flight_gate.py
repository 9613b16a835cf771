"""When streamed setpoints may reach a drone, as a Crazyswarm operator would have it.

A Crazyflie's low-level setpoints override its high-level commander, so a
planner streaming during a takeoff would cut the takeoff short, and one still
streaming after a land would lift the drone again. The gate, per drone:

- grounded (start, and after land / stop / emergency): setpoints are held back
  until a takeoff command (unless `require_takeoff` is off: then they start
  the motors, as on the firmware);
- high-level until t_end (takeoff, go_to): held back until the manoeuvre's
  duration has passed, then the drone streams;
- streaming: forwarded. No setpoint for `watchdog_s` (the firmware's 0.5 s
  commander watchdog) raises one warning until setpoints resume; none for
  `land_after_s` (when set) makes the manager land it, once.

Held-back setpoints are still acknowledged in lockstep (the tick was answered).
Times are the radio manager's clock (sim seconds in lockstep).
"""

from __future__ import annotations

from dataclasses import dataclass

_EPS_S = 1e-9
LAND_SPEED_M_S = 0.5  # a high-level land's duration: the drop / this, at least LAND_MIN_S
LAND_MIN_S = 2.0


def land_duration_s(drop_m: float) -> float:
    """How long a high-level land of drop_m is given."""
    return max(LAND_MIN_S, drop_m / LAND_SPEED_M_S)


@dataclass
class FlightGate:
    """One drone's gate. `allows(t)` -> (forward?, why not)."""

    require_takeoff: bool = True
    watchdog_s: float = 0.5
    land_after_s: float = 0.0  # 0: never
    grounded: bool = True
    high_level_until: float | None = None
    last_setpoint_t: float | None = None
    watchdog_warned: bool = False

    def __post_init__(self) -> None:
        self.grounded = self.require_takeoff

    def takeoff(self, t: float, duration_s: float) -> None:
        self.grounded = False
        self.high_level_until = t + duration_s
        self.last_setpoint_t = None

    def go_to(self, t: float, duration_s: float) -> None:
        self.high_level_until = t + duration_s
        self.last_setpoint_t = None

    def ground(self) -> None:
        """land, stop, emergency: no setpoints until the next takeoff."""
        self.grounded = self.require_takeoff
        self.high_level_until = None
        self.last_setpoint_t = None

    def hold_down(self) -> None:
        """The radio manager landed the drone on its own (its setpoints stopped): no setpoints until the next
        takeoff, even without require_takeoff, or a planner that resumes would lift it out of the land."""
        self.ground()
        self.grounded = True

    def allows(self, t: float) -> tuple[bool, str]:
        if self.grounded:
            return False, "not taken off (or landed)"
        if self.high_level_until is not None:
            if t < self.high_level_until - _EPS_S:
                return False, "a high-level takeoff / go_to is under way"
            self.high_level_until = None
        return True, ""

    def forwarded(self, t: float) -> None:
        self.last_setpoint_t = t
        self.watchdog_warned = False

    def watchdog_due(self, t: float) -> bool:
        """True once when the drone was streaming and no setpoint came for watchdog_s."""
        if self.last_setpoint_t is None or self.watchdog_warned:
            return False
        if t - self.last_setpoint_t >= self.watchdog_s - _EPS_S:
            self.watchdog_warned = True
            return True
        return False

    def land_due(self, t: float) -> bool:
        """True when the drone was streaming and no setpoint came for land_after_s (set); the land then grounds
        the gate, so once."""
        return (self.land_after_s > 0 and self.last_setpoint_t is not None
                and t - self.last_setpoint_t >= self.land_after_s - _EPS_S)
