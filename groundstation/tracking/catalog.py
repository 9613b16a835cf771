"""What the mission says is in the room, under the names motion capture uses.

Drones are the mission's enabled robots (mocap body name = robot name). Obstacles
are named by the mission (`name:`) or, when unnamed, `static<i>` / `dynamic<i>`
(i = index in its list). The sim names its obstacles' rigid bodies with these
names and the tracker reads radii and the static map from here, so the two agree.
"""

from __future__ import annotations

from dataclasses import dataclass

from groundstation.mission import DynamicObstacle, Mission, StaticObstacle
from groundstation.mission.checks import obstacle_bodies


@dataclass(frozen=True)
class DroneInfo:
    """A drone: name, group, collision radius m, initial position [x, y, z] m, radio URI."""

    name: str
    group: str
    radius: float
    initial_position: tuple[float, float, float]
    uri: str


@dataclass(frozen=True)
class ObstacleInfo:
    """An obstacle: name, radius m, whether it stands still, and its mission record."""

    name: str
    radius: float
    static: bool
    source: StaticObstacle | DynamicObstacle

    @property
    def moving(self) -> bool:
        """Dynamic with a non-zero amplitude: motion capture sees it (a static one is a surveyed map entry)."""
        return not self.static and self.source.amplitude > 0  # type: ignore[union-attr]


@dataclass(frozen=True)
class RoomCatalog:
    """Drones in mission order, obstacles (static first), groups in order of appearance, floor height m."""

    drones: tuple[DroneInfo, ...]
    obstacles: tuple[ObstacleInfo, ...]
    groups: tuple[str, ...]
    floor: float

    @classmethod
    def from_mission(cls, mission: Mission) -> RoomCatalog:
        """The catalog of a loaded mission (its checks gave every body its own name)."""
        drones = tuple(DroneInfo(r.name, r.group, mission.robot_type(r).radius, tuple(r.initial_position), r.uri)
                       for r in mission.drones)
        obstacles = tuple(ObstacleInfo(name, ob.radius, kind == "static" or ob.amplitude == 0,  # type: ignore[union-attr]
                                       ob) for name, kind, _, ob in obstacle_bodies(mission))
        return cls(drones, obstacles, tuple(mission.group_names), mission.arena.floor)

    @property
    def drone_names(self) -> tuple[str, ...]:
        return tuple(d.name for d in self.drones)

    def drone(self, name: str) -> DroneInfo | None:
        return next((d for d in self.drones if d.name == name), None)

    def obstacle(self, name: str) -> ObstacleInfo | None:
        return next((o for o in self.obstacles if o.name == name), None)
