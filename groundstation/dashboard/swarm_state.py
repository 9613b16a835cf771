"""What the dashboard knows of the swarm at the newest stamp: each drone's estimate, plan and fate,
the current pattern and the obstacle tracks, kept up to date from bus payloads.

Pure bookkeeping (no rerun, no bus): the recorder applies payloads in arrival order and draws from it.
"""

from __future__ import annotations

from collections import deque
from dataclasses import dataclass, field

import numpy as np

from groundstation.bus.keys import DEFAULT_GROUP
from groundstation.bus.payloads import DroneState, Event, ObstacleTracks, PatternUpdate, Plan, Setpoint
from groundstation.mission.schema import Mission

DRONE_STATES = ("flying", "landed", "lost", "crashed", "killed")
LANDED_HEIGHT_M = 0.05  # above the floor: a drone at most this high is on the ground
HISTORY = 64  # states and plans kept per drone, so that a frame can be drawn from those of its own time


@dataclass
class DroneRecord:
    """One drone as the dashboard sees it. killed_s / crashed_s / left_swarm_s: the mission time of the event
    that said so (None: it did not happen); from then on the drone has that status."""

    name: str
    group: str = DEFAULT_GROUP
    state: DroneState | None = None
    killed_s: float | None = None
    crashed_s: float | None = None
    left_swarm_s: float | None = None
    history: deque[DroneState] = field(default_factory=lambda: deque(maxlen=HISTORY))
    plans: deque[Plan] = field(default_factory=lambda: deque(maxlen=HISTORY))

    def state_at(self, t_s: float | None) -> DroneState | None:
        """The newest state stamped at or before t_s (the newest of all for None)."""
        if t_s is None:
            return self.state
        return next((s for s in reversed(self.history) if s.stamp_s <= t_s + 1e-9), None)

    def plan_before(self, t_s: float) -> Plan | None:
        """The newest plan stamped before t_s: the one its neighbours' planning cycles at t_s could have read."""
        return next((p for p in reversed(self.plans) if p.stamp_s < t_s - 1e-9), None)

    def status(self, floor: float = 0.0, t_s: float | None = None) -> str:
        """One of DRONE_STATES at mission time t_s (now for None), the worst that applies:
        crashed > killed > lost > landed > flying.

        lost: the tracker has no pose (DroneState.lost) or the sequencer dropped the drone (drone_lost);
        landed: at most LANDED_HEIGHT_M above the floor (also before the first state arrives).
        killed / crashed / left the swarm hold from their event's stamp on.
        """
        state = self.state_at(t_s)

        def since(event_s: float | None) -> bool:
            return event_s is not None and (t_s is None or event_s <= t_s + 1e-9)

        if since(self.crashed_s):
            return "crashed"
        if since(self.killed_s):
            return "killed"
        if since(self.left_swarm_s) or (state is not None and state.lost):
            return "lost"
        if state is None or state.position[2] <= floor + LANDED_HEIGHT_M:
            return "landed"
        return "flying"


class SwarmState:
    """The drones (mission order first, then in order of appearance), pattern and tracks; `now_s` is the
    newest payload stamp seen (the mission clock)."""

    def __init__(self, mission: Mission | None = None) -> None:
        self.drones: dict[str, DroneRecord] = {}
        self.patterns: list[PatternUpdate] = []   # by stamp: a frame is drawn with the pattern of its time
        self.tracks: deque[ObstacleTracks] = deque(maxlen=HISTORY)
        self.now_s: float | None = None
        self.floor = 0.0
        if mission is not None:
            self.set_mission(mission)

    def set_mission(self, mission: Mission) -> None:
        """Take the drone list, groups and floor height from the mission (drones already seen are kept)."""
        self.floor = mission.arena.floor
        known = self.drones
        self.drones = {}
        for robot in mission.drones:
            record = known.pop(robot.name, None) or DroneRecord(robot.name)
            record.group = robot.group
            self.drones[robot.name] = record
        self.drones.update(known)

    def drone(self, name: str) -> DroneRecord:
        record = self.drones.get(name)
        if record is None:
            record = self.drones[name] = DroneRecord(name)
        return record

    def _saw(self, stamp_s: float) -> None:
        self.now_s = stamp_s if self.now_s is None else max(self.now_s, stamp_s)

    def apply_state(self, state: DroneState) -> DroneRecord:
        """Keep the state; record.state stays the newest by stamp (one drone's states arrive in order)."""
        record = self.drone(state.drone)
        record.history.append(state)
        if record.state is None or state.stamp_s >= record.state.stamp_s:
            record.state = state
        self._saw(state.stamp_s)
        return record

    def apply_plan(self, plan: Plan) -> DroneRecord:
        record = self.drone(plan.drone)
        record.plans.append(plan)
        record.group = plan.group
        self._saw(plan.stamp_s)
        return record

    def apply_setpoint(self, setpoint: Setpoint) -> DroneRecord:
        """Note the drone and the setpoint's stamp."""
        record = self.drone(setpoint.drone)
        self._saw(setpoint.stamp_s)
        return record

    def apply_event(self, event: Event) -> DroneRecord | None:
        """Note a kill, crash or drone_lost at its stamp; the record of the drone it concerns (None: the mission)."""
        self._saw(event.stamp_s)
        if event.drone is None:
            return None
        record = self.drone(event.drone)
        attribute = {"kill": "killed_s", "crash": "crashed_s", "drone_lost": "left_swarm_s"}.get(event.kind)
        if attribute is not None:
            earlier = getattr(record, attribute)
            setattr(record, attribute, event.stamp_s if earlier is None else min(earlier, event.stamp_s))
        return record

    def apply_pattern(self, pattern: PatternUpdate) -> None:
        self.patterns.append(pattern)
        self.patterns.sort(key=lambda p: p.stamp_s)
        self._saw(pattern.stamp_s)

    def pattern_at(self, t_s: float) -> PatternUpdate | None:
        """The pattern in force at mission time t_s (the newest stamped at or before it)."""
        return next((p for p in reversed(self.patterns) if p.stamp_s <= t_s + 1e-9), None)

    def apply_tracks(self, tracks: ObstacleTracks) -> None:
        self.tracks.append(tracks)
        self._saw(tracks.stamp_s)

    def tracks_at(self, t_s: float) -> ObstacleTracks | None:
        """The newest obstacle tracks stamped at or before t_s."""
        return next((t for t in reversed(self.tracks) if t.stamp_s <= t_s + 1e-9), None)

    def status_counts(self, t_s: float | None = None) -> dict[str, int]:
        """How many drones are in each of DRONE_STATES at mission time t_s (now for None)."""
        counts = dict.fromkeys(DRONE_STATES, 0)
        for record in self.drones.values():
            counts[record.status(self.floor, t_s)] += 1
        return counts

    def flying(self, group: str | None = None, t_s: float | None = None) -> list[DroneRecord]:
        """Drones flying at mission time t_s (now for None), of `group` if given, in order: those the
        formation is made of."""
        return [r for r in self.drones.values()
                if r.status(self.floor, t_s) == "flying" and (group is None or r.group == group)]

    @staticmethod
    def positions(records: list[DroneRecord], t_s: float | None = None) -> np.ndarray:
        """[N, 3] m, the estimates of `records` at t_s (each must have one; now for None)."""
        return np.array([r.state_at(t_s).position for r in records], dtype=np.float64).reshape(-1, 3)
