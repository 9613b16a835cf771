"""The radio manager's pure parts: setpoints and commands -> CRTP packets on a RadioDriver (no bus here).

flight_gate  per-drone rules: when may streamed setpoints reach a drone (after takeoff, not during a
             high-level manoeuvre, not after a land), and the commander-watchdog warning
latency      percentiles of the mocap-frame -> setpoint-at-drone latency, whole and by stage
manager      RadioManager: links, setpoint / command / pose forwarding, lockstep acks, radio statistics
docs/runtime.md ("gs radio") describes the behaviour.
"""

from groundstation.radio.flight_gate import FlightGate
from groundstation.radio.latency import LatencySamples, StageSamples
from groundstation.radio.manager import Outbox, PositionFold, RadioManager, RadioManagerConfig

__all__ = ["FlightGate", "LatencySamples", "Outbox", "PositionFold", "RadioManager", "RadioManagerConfig",
           "StageSamples"]
