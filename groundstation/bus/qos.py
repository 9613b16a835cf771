"""Quality of service per key: congestion control, priority and express, in realtime and lockstep.

Why (docs/bus.md "QoS" has the long form; numbers from shared/API-NOTES.md):
- Lockstep: BLOCK everywhere. Results must not depend on machine load, and
  DROP lost 18-55 % of 1 KiB bursts on loopback, which is what a lockstep
  sim running flat out produces. A frozen peer stalls lockstep anyway.
- Realtime: DROP for everything that the next message supersedes (mocap
  frames, states, tracks, plans, setpoints, status, stats). DROP only drops
  when a transmission queue is full, i.e. when a peer stalls; with BLOCK one
  frozen subscriber (a dashboard under SIGSTOP) would stall every publisher
  until its lease expires (9.5 s by default), and a stale setpoint is worth
  less than a fresh one. BLOCK where one lost message breaks a protocol or an
  operator's intent: events, mission pattern/phase, radio commands (land,
  emergency) and the lockstep clock.
- One priority (DATA) for the whole data path, because zenoh keeps the order
  of one session's messages only within a priority, and lockstep relies on it
  (radio/ack after that tick's sim/air packets). radio/cmd is REAL_TIME so an
  emergency overtakes queued setpoints; status and stats are DATA_LOW.
- express (no batching) on the control path, where latency counts.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

from zenoh import CongestionControl, KeyExpr, Priority

from groundstation.bus import keys

BLOCK, DROP = CongestionControl.BLOCK, CongestionControl.DROP


@dataclass(frozen=True)
class Qos:
    """What to pass to session.declare_publisher / session.put for one key."""

    congestion_control: CongestionControl
    priority: Priority
    express: bool

    def kwargs(self) -> dict[str, Any]:
        return {"congestion_control": self.congestion_control, "priority": self.priority, "express": self.express}


# key template -> (realtime congestion control, lockstep congestion control, priority, express)
TABLE: dict[str, tuple[CongestionControl, CongestionControl, Priority, bool]] = {
    keys.MOCAP_FRAME: (DROP, BLOCK, Priority.DATA, True),
    keys.STATES: (DROP, BLOCK, Priority.DATA, True),
    keys.ALL_STATES: (DROP, BLOCK, Priority.DATA, True),
    keys.OBSTACLE_TRACKS: (DROP, BLOCK, Priority.DATA, True),
    keys.ALL_GROUP_OBSTACLE_TRACKS: (DROP, BLOCK, Priority.DATA, True),
    keys.ALL_PLANS: (DROP, BLOCK, Priority.DATA, True),
    keys.ALL_SETPOINTS: (DROP, BLOCK, Priority.DATA, True),
    keys.ALL_AIR: (DROP, BLOCK, Priority.DATA, True),
    keys.SIM_CLOCK: (BLOCK, BLOCK, Priority.DATA, True),
    keys.RADIO_ACK: (BLOCK, BLOCK, Priority.DATA, True),
    keys.SEQUENCER_ACK: (BLOCK, BLOCK, Priority.DATA, True),
    keys.SIM_TRUTH: (DROP, BLOCK, Priority.DATA, False),
    keys.MISSION_PATTERN: (BLOCK, BLOCK, Priority.DATA, True),
    keys.MISSION_PHASE: (BLOCK, BLOCK, Priority.DATA, True),
    keys.EVENTS: (BLOCK, BLOCK, Priority.DATA, False),
    keys.RADIO_CMD: (BLOCK, BLOCK, Priority.REAL_TIME, True),
    keys.STATUS: (DROP, DROP, Priority.DATA_LOW, False),
    keys.RADIO_STATS: (DROP, DROP, Priority.DATA_LOW, False),
    keys.ALL_WORKER_RATES: (DROP, DROP, Priority.DATA_LOW, False),
}

_TEMPLATES = [(KeyExpr(template), template) for template in TABLE]


def qos(key: str, *, lockstep: bool) -> Qos:
    """The QoS of a concrete key (or of one of the templates above); KeyError for a key not in the table."""
    expr = KeyExpr(key)
    for template_expr, template in _TEMPLATES:
        if template_expr.includes(expr):
            realtime_cc, lockstep_cc, priority, express = TABLE[template]
            return Qos(lockstep_cc if lockstep else realtime_cc, priority, express)
    raise KeyError(f"no QoS entry for key {key!r}: add it to groundstation.bus.qos.TABLE and docs/bus.md")
