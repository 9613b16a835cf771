"""The few mission settings the dashboard draws with, with the planner's defaults when no mission is known."""

from __future__ import annotations

from dataclasses import dataclass

from groundstation.mission.schema import Mission
from groundstation.planner import PlannerConfig

DEFAULT_ARENA = (-3.0, -3.0, 3.0, 3.0)  # m, what the views frame until a mission says otherwise


@dataclass(frozen=True)
class DrawSettings:
    """horizon steps and dt_s of the obstacle prediction; agent_radius, sensing_radius (m) and
    max_neighbours of the links; r_occupy and grid_spacing (m) of the unoccupied cells; flight_height (m)
    where 2D things (pattern, predictions) are drawn; refresh_s: mission time between two updates of the derived drawings and metrics."""

    horizon: int = 15
    dt_s: float = 0.1
    agent_radius: float = 0.2
    sensing_radius: float = 3.0
    max_neighbours: int = 8
    r_occupy: float = 0.6
    grid_spacing: float = 0.1
    flight_height: float = 1.0
    refresh_s: float = 0.1
    arena: tuple[float, float, float, float] = DEFAULT_ARENA
    floor: float = 0.0
    ceiling: float = 2.5

    @classmethod
    def from_mission(cls, mission: Mission | None) -> DrawSettings:
        planner = PlannerConfig.from_mapping(mission.planner if mission is not None else None)
        common = dict(horizon=planner.horizon, dt_s=planner.dt, agent_radius=planner.agent_radius,
                      sensing_radius=planner.sensing_radius, max_neighbours=planner.max_neighbours,
                      r_occupy=planner.attraction.r_occupy, grid_spacing=planner.attraction.grid_spacing)
        if mission is None:
            return cls(**common)
        return cls(**common, flight_height=mission.takeoff.height,
                   refresh_s=mission.clock.dt_s, arena=mission.arena.box, floor=mission.arena.floor,
                   ceiling=mission.arena.ceiling)
