"""The run summary (`gs launch --summary PATH`): what the sequencer saw, as the JSON of docs/cli.md.

Fixed field names (shared/DESIGN.md): mission, completed, phases[name, pattern, start_s, end_s,
converged, coverage, uniformity, pattern_score, agents_alive], survival, collisions,
min_separation_m, kills, wall_time_s, sim_time_s. Added: each phase's ended_by, planner_hz and
latency_ms figures per drone, the clock mode, worker deaths and redispatches, and the lockstep
ticks that went on without every answer (tick_timeouts: from there on the run depended on the
host's speed, so its figures may not repeat), and the setpoints held at the arena's edge (geofence).

Survival, collisions and the minimum separation come from sim/truth (true positions), never from
what the planners saw: a collision is two drone centres closer than the sum of their radii
(EVALUATION.md), or a crash the sim reports (an obstacle hit).
"""

from __future__ import annotations

import json
import math
from collections import deque
from collections.abc import Mapping, Sequence
from dataclasses import asdict, dataclass
from typing import Any

import numpy as np

from groundstation.bus.payloads import Event, LatencyStage, RadioStats, SimTruth

SAMPLES_KEPT = 20000  # planner-rate samples kept per drone
EVENTS_KEPT = 20  # events of a kind listed in the summary (all are counted)


def pattern_label(desc: Any) -> str:
    """A short name of a phase's pattern for people: the shape name, else the description as JSON."""
    if isinstance(desc, str):
        return desc
    if isinstance(desc, Mapping) and isinstance(desc.get("name"), str):
        return str(desc["name"])
    return json.dumps(desc, sort_keys=True, separators=(",", ":"))


@dataclass(frozen=True)
class PhaseRecord:
    """One phase as it ran: mission times s, figures at its end (fractions), drones in the swarm at its end."""

    name: str
    pattern: str
    start_s: float
    end_s: float
    converged: bool
    coverage: float | None
    uniformity: float | None
    pattern_score: float | None
    agents_alive: int
    ended_by: str


class TruthMonitor:
    """Collisions and the minimum separation over a run, from sim/truth.

    radii: drone -> body radius m. Separation is the 3-D centre distance between two drones that have
    not crashed (a drone landed on the floor is far below one flying over it), sampled at every sim/truth
    (once per tick); the sim's crash events, detected at its physics rate, add their contact distance.
    """

    def __init__(self, radii: Mapping[str, float]) -> None:
        self.radii = dict(radii)
        self.collided: set[str] = set()
        self.min_separation_m = math.inf
        self.closest_pair: tuple[str, str] | None = None
        self.closest_sim_s: float | None = None  # when: sim time, the recording's sim_time timeline
        self.first_t_s: float | None = None
        self.last_t_s: float | None = None

    def add_crash(self, event: Event) -> None:
        """A sim crash event (gs/events kind crash): the drone, and for a drone-drone crash the other one, collided.
        The sim detects contact at its physics rate, so its distance enters the minimum separation."""
        if event.drone in self.radii:
            self.collided.add(event.drone)
        other, distance = event.data.get("other"), event.data.get("distance_m")
        if event.data.get("kind") == "drone-drone" and other in self.radii:
            self.collided.add(other)
            if isinstance(distance, (int, float)) and distance < self.min_separation_m:
                self.min_separation_m = float(distance)
                self.closest_pair = (event.drone, other)
                self.closest_sim_s = event.stamp_s

    def add(self, truth: SimTruth) -> None:
        if self.first_t_s is None:
            self.first_t_s = truth.t_s
        self.last_t_s = truth.t_s
        self.collided.update(d for d in truth.crashed if d in self.radii)
        names = [d for d in truth.positions if d in self.radii and d not in truth.crashed]
        if len(names) < 2:
            return
        p = np.stack([truth.positions[d] for d in names])
        dist = np.linalg.norm(p[:, None, :] - p[None, :, :], axis=-1)
        np.fill_diagonal(dist, np.inf)
        i, j = np.unravel_index(int(np.argmin(dist)), dist.shape)
        if dist[i, j] < self.min_separation_m:
            self.min_separation_m = float(dist[i, j])
            self.closest_pair = (names[i], names[j])
            self.closest_sim_s = truth.t_s
        contact = np.array([self.radii[d] for d in names])
        hit = dist < contact[:, None] + contact[None, :]
        self.collided.update(names[k] for k in np.flatnonzero(hit.any(axis=1)))


class RateAndLatency:
    """Planner rates (Hz, as each worker reports them: WorkerRate) and the radio manager's latency figures.

    Latency is the radio manager's: mocap frame a setpoint was planned from -> that setpoint's arrival
    at the drone (RadioStats.frame_latency_ms_*), per drone over its last window and per radio over
    the whole run, in mission-clock ms.
    """

    def __init__(self) -> None:
        self.planner_hz: dict[str, float] = {}
        self._hz_samples: dict[str, deque[float]] = {}
        self.link_p95_ms: dict[str, float] = {}
        self.run_ms: dict[str, tuple[float | None, float | None]] = {}
        self.run_stages: tuple[LatencyStage, ...] = ()  # the radio manager's, over all its drones
        self.ack_rate: dict[str, float | None] = {}  # each drone's link over the last window
        self.link_errors: dict[str, tuple[int, str | None]] = {}  # drones whose links reported errors: count, last

    def add_rate(self, drone: str, hz: float) -> None:
        self.planner_hz[drone] = hz
        self._hz_samples.setdefault(drone, deque(maxlen=SAMPLES_KEPT)).append(hz)

    def add_radio(self, stats: RadioStats) -> None:
        for link in stats.links:
            if link.frame_latency_ms_p95 is not None:
                self.link_p95_ms[link.drone] = link.frame_latency_ms_p95
            self.ack_rate[link.drone] = link.ack_rate
            if link.errors:
                self.link_errors[link.drone] = (link.errors, link.last_error)
        if stats.run_frame_latency_ms_p95 is not None:
            self.run_ms[stats.radio] = (stats.run_frame_latency_ms_p50, stats.run_frame_latency_ms_p95)
        if stats.run_stages:
            self.run_stages = stats.run_stages

    def latency_ms(self, drone: str) -> float | None:
        """The drone's latency p95 over the radio manager's last window, ms (None before the first)."""
        return self.link_p95_ms.get(drone)

    def figures(self) -> dict[str, Any]:
        """{"planner_hz": {...}, "latency_ms": {...}, "link_errors": {...}}: planner rate per drone (median over
        the run), min and mean over drones; latency p50 / p95 over the run (the worst radio), per radio and per
        drone, and by stage (realtime; empty in lockstep); the link errors the radio's driver reported, in all and
        per drone with the last one's message (none with the mocked radio)."""
        hz = {d: float(np.median(s)) for d, s in self._hz_samples.items() if s}
        p50 = [v[0] for v in self.run_ms.values() if v[0] is not None]
        p95 = [v[1] for v in self.run_ms.values() if v[1] is not None]
        return {
            "planner_hz": {
                "min": min(hz.values()) if hz else None,
                "mean": float(np.mean(list(hz.values()))) if hz else None,
                "per_drone_median": dict(sorted(hz.items())),
            },
            "latency_ms": {
                "p50": max(p50) if p50 else None,
                "p95": max(p95) if p95 else None,
                "per_radio_p95": {r: v[1] for r, v in sorted(self.run_ms.items())},
                "per_drone_last_p95": dict(sorted(self.link_p95_ms.items())),
                "stages": {st.stage: st.figures() for st in self.run_stages},
            },
            "link_errors": {
                "count": sum(n for n, _ in self.link_errors.values()),
                "per_drone": {d: {"errors": n, "last_error": last}
                              for d, (n, last) in sorted(self.link_errors.items())},
            },
        }


class EventTally:
    """Events of one kind from gs/events, as the summary reports them: count, the distinct values of
    data[`distinct`] (every event where None); first: the first EVENTS_KEPT events, each with its data[`fields`]."""

    def __init__(self, *, fields: tuple[str, ...], distinct: str | None = None) -> None:
        self.fields = fields
        self.distinct = distinct
        self.seen: set[Any] = set()
        self.events = 0
        self.first: list[dict[str, Any]] = []

    def add(self, event: Event) -> None:
        self.events += 1
        if self.distinct is not None:
            value = event.data.get(self.distinct)
            if isinstance(value, (int, str)):
                self.seen.add(value)
        if len(self.first) < EVENTS_KEPT:
            self.first.append({**{f: event.data.get(f) for f in self.fields}, "sim_s": event.stamp_s,
                               "source": event.source, "message": event.message})

    @property
    def count(self) -> int:
        return self.events if self.distinct is None else len(self.seen)

    def figures(self) -> dict[str, Any]:
        return {"count": self.count, "first": list(self.first)}


def tick_timeouts() -> EventTally:
    """Lockstep ticks that went on without every answer, from the tick_timeout events of the radio manager (it
    sent a tick's traffic without some of it: what came later went on air out of order) and of the sim (it
    stepped past the tick): distinct ticks, both sources."""
    return EventTally(fields=("tick",), distinct="tick")


def geofence_holds() -> EventTally:
    """Setpoints the radio manager held inside the arena (radio.geofence), one geofence event per excursion."""
    return EventTally(fields=("drone", "outside_m"))


def run_summary(*, mission: str, completed: bool, phases: Sequence[PhaseRecord], drones: int, truth: TruthMonitor,
                kills: Sequence[Mapping[str, Any]], wall_time_s: float, sim_time_s: float, clock: str,
                rates: RateAndLatency, tick_timeouts: EventTally, geofence: EventTally,
                worker_deaths: Sequence[Mapping[str, Any]] = (),
                redispatches: Sequence[Mapping[str, Any]] = ()) -> dict[str, Any]:
    """The summary JSON object (docs/cli.md "Run summary")."""
    collided = sorted(truth.collided)
    return {
        "mission": mission,
        "completed": completed,
        "phases": [asdict(p) for p in phases],
        "survival": (drones - len(collided)) / drones if drones else None,
        "collisions": len(collided),
        "collided": collided,
        "min_separation_m": truth.min_separation_m if math.isfinite(truth.min_separation_m) else None,
        "closest_pair": list(truth.closest_pair) if truth.closest_pair else None,
        "closest_at_sim_s": truth.closest_sim_s,
        "kills": [dict(k) for k in kills],
        "wall_time_s": wall_time_s,
        "sim_time_s": sim_time_s,
        "clock": clock,
        "tick_timeouts": tick_timeouts.figures(),
        "geofence": geofence.figures(),
        **rates.figures(),
        "worker_deaths": [dict(w) for w in worker_deaths],
        "redispatches": [dict(r) for r in redispatches],
    }
