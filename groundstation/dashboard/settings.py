"""The few mission settings the dashboard draws with, with the planner's defaults when no mission is known."""

from __future__ import annotations

from dataclasses import dataclass

from groundstation.mission.schema import Mission
from groundstation.planner import PlannerConfig

DEFAULT_ARENA = (-3.0, -3.0, 3.0, 3.0)  # m, what the views frame until a mission says otherwise


@dataclass(frozen=True)
class DrawSettings:
    """horizon steps and dt_s of the obstacle prediction; agent_radius (m) of the drones; r_occupy and
    grid_spacing (m) of the unoccupied cells, and phase_cells the same
    pair for each phase (a phase's own attraction gains may change them); flight_height (m)
    where 2D things (pattern, predictions) are drawn; refresh_s: mission time between two updates of the derived drawings and metrics."""

    horizon: int = 15
    dt_s: float = 0.1
    agent_radius: float = 0.2
    r_occupy: float = 0.6
    grid_spacing: float = 0.1
    phase_cells: tuple[tuple[float, float], ...] = ()
    flight_height: float = 1.0
    refresh_s: float = 0.1
    arena: tuple[float, float, float, float] = DEFAULT_ARENA
    floor: float = 0.0
    ceiling: float = 2.5

    @classmethod
    def from_mission(cls, mission: Mission | None) -> DrawSettings:
        planner = PlannerConfig.from_mapping(mission.planner if mission is not None else None)
        common = dict(horizon=planner.horizon, dt_s=planner.dt, agent_radius=planner.agent_radius,
                      r_occupy=planner.attraction.r_occupy, grid_spacing=planner.attraction.grid_spacing)
        if mission is None:
            return cls(**common)
        phases = planner.for_phases([phase.planner for phase in mission.phases])
        return cls(**common, phase_cells=tuple((c.attraction.r_occupy, c.attraction.grid_spacing) for c in phases),
                   flight_height=mission.takeoff.height,
                   refresh_s=mission.clock.dt_s, arena=mission.arena.box, floor=mission.arena.floor,
                   ceiling=mission.arena.ceiling)

    def cells_of(self, phase_index: int) -> tuple[float, float]:
        """(r_occupy, grid_spacing) m of the unoccupied cells the planners see in that phase."""
        if 0 <= phase_index < len(self.phase_cells):
            return self.phase_cells[phase_index]
        return self.r_occupy, self.grid_spacing
