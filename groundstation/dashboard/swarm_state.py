"""What the dashboard knows of the swarm at the newest stamp: each drone's estimate, plan and fate,
the current pattern and the obstacle tracks, kept up to date from bus payloads.

Pure bookkeeping (no rerun, no bus): the recorder applies payloads in arrival order and draws from it.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from groundstation.bus.keys import DEFAULT_GROUP
from groundstation.bus.payloads import DroneState, Event, ObstacleTracks, PatternUpdate, Plan, Setpoint
from groundstation.mission.schema import Mission

DRONE_STATES = ("flying", "landed", "lost", "crashed", "killed")
LANDED_HEIGHT_M = 0.05  # above the floor: a drone at most this high is on the ground


@dataclass
class DroneRecord:
    """One drone as the dashboard sees it; killed / crashed / left_swarm stick once an event said so."""

    name: str
    group: str = DEFAULT_GROUP
    state: DroneState | None = None
    plan: Plan | None = None
    latency_ms: float | None = None
    killed: bool = False
    crashed: bool = False
    left_swarm: bool = False

    def status(self, floor: float = 0.0) -> str:
        """One of DRONE_STATES, the worst that applies: crashed > killed > lost > landed > flying.

        lost: the tracker has no pose (DroneState.lost) or the sequencer dropped the drone (drone_lost);
        landed: at most LANDED_HEIGHT_M above the floor (also before the first state arrives).
        """
        if self.crashed:
            return "crashed"
        if self.killed:
            return "killed"
        if self.left_swarm or (self.state is not None and self.state.lost):
            return "lost"
        if self.state is None or self.state.position[2] <= floor + LANDED_HEIGHT_M:
            return "landed"
        return "flying"


class SwarmState:
    """The drones (mission order first, then in order of appearance), pattern and tracks; `now_s` is the
    newest payload stamp seen (the mission clock)."""

    def __init__(self, mission: Mission | None = None) -> None:
        self.drones: dict[str, DroneRecord] = {}
        self.pattern: PatternUpdate | None = None
        self.tracks: ObstacleTracks | None = None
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
        record = self.drone(state.drone)
        record.state = state
        self._saw(state.stamp_s)
        return record

    def apply_plan(self, plan: Plan) -> DroneRecord:
        record = self.drone(plan.drone)
        record.plan = plan
        record.group = plan.group
        self._saw(plan.stamp_s)
        return record

    def apply_setpoint(self, setpoint: Setpoint) -> DroneRecord:
        """Planning latency: the setpoint's stamp minus the stamp of the mocap frame it was planned from."""
        record = self.drone(setpoint.drone)
        record.latency_ms = 1000.0 * (setpoint.stamp_s - setpoint.frame_stamp_s)
        self._saw(setpoint.stamp_s)
        return record

    def apply_event(self, event: Event) -> None:
        if event.drone is not None:
            record = self.drone(event.drone)
            if event.kind == "kill":
                record.killed = True
            elif event.kind == "crash":
                record.crashed = True
            elif event.kind == "drone_lost":
                record.left_swarm = True
        self._saw(event.stamp_s)

    def apply_pattern(self, pattern: PatternUpdate) -> None:
        self.pattern = pattern
        self._saw(pattern.stamp_s)

    def apply_tracks(self, tracks: ObstacleTracks) -> None:
        self.tracks = tracks
        self._saw(tracks.stamp_s)

    def status_counts(self) -> dict[str, int]:
        """How many drones are in each of DRONE_STATES."""
        counts = dict.fromkeys(DRONE_STATES, 0)
        for record in self.drones.values():
            counts[record.status(self.floor)] += 1
        return counts

    def flying(self, group: str | None = None) -> list[DroneRecord]:
        """Drones whose status is flying (of `group` if given), in order: those the formation is made of."""
        return [r for r in self.drones.values()
                if r.status(self.floor) == "flying" and (group is None or r.group == group)]

    @staticmethod
    def positions(records: list[DroneRecord]) -> np.ndarray:
        """[N, 3] m, the estimates of `records` (each must have a state)."""
        return np.array([r.state.position for r in records], dtype=np.float64).reshape(-1, 3)
