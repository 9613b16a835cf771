"""Pure functions from payloads, mission data and geometry to rerun archetypes (no bus, no stream).

Entity paths are fixed here too (docs/dashboard.md lists them), so that the recorder, the batch
logger and the readers of a recording agree on them.
"""

from __future__ import annotations

import re
from collections.abc import Sequence

import numpy as np
import rerun as rr

from groundstation.bus.payloads import Event, ObstacleTracks, PhaseUpdate, Plan
from groundstation.dashboard import geometry
from groundstation.mission.schema import Mission

# --- entity paths ---------------------------------------------------------------------------------

WORLD = "world"
ARENA_FLOOR = "world/arena/floor"
ARENA_WALLS = "world/arena/walls"    # ceiling and vertical edges: left out of the top-down view
STATIC_OBSTACLES = "world/obstacles/static"
LINKS = "world/links"
LOG_PHASE = "log/phase"
LOG_EVENTS = "log/events"
LOG_DASHBOARD = "log/dashboard"
DROPPED_FRAMES = "telemetry/dashboard/dropped_frames"
QUEUE_DEPTH = "telemetry/dashboard/queue_depth"
MIN_SEPARATION = "telemetry/safety/min_separation_m"
AGENTS_ALIVE = "telemetry/swarm/agents_alive"
FORMATION_METRICS = ("coverage", "uniformity", "pattern_score")

_CHUNK_RE = re.compile(r"[^A-Za-z0-9_-]+")


def slug(text: str) -> str:
    """A name safe as one entity-path chunk: 'radio://0/80/2M' -> 'radio-0-80-2M'."""
    return _CHUNK_RE.sub("-", text).strip("-") or "unnamed"


def drone_path(drone: str) -> str:
    return f"world/drones/{drone}"


def plan_path(drone: str) -> str:
    return f"world/drones/{drone}/plan"


def obstacle_path(track_id: str) -> str:
    return f"world/obstacles/dynamic/{slug(track_id)}"


def pattern_path(group: str) -> str:
    return f"world/pattern/{group}"


def status_count_path(status: str) -> str:
    """telemetry/swarm/<status>: how many drones are flying, landed, lost, crashed, killed."""
    return f"telemetry/swarm/{status}"


def formation_path(group: str, metric: str) -> str:
    return f"telemetry/formation/{group}/{metric}"


def planner_rate_path(drone: str) -> str:
    return f"telemetry/planner/rate_hz/{drone}"


def planning_time_path(drone: str, measure: str = "planning_ms") -> str:
    """measure: "planning_ms" (Setpoint.planning_ms, wall time) or "planning_cpu_ms" (the CPU time in it)."""
    return f"telemetry/planner/{measure}/{drone}"


def worker_path(worker: str, quantity: str) -> str:
    return f"telemetry/workers/{slug(worker)}/{quantity}"


def link_path(quantity: str, name: str) -> str:
    return f"telemetry/radio/{quantity}/{slug(name)}"


# --- colours ----------------------------------------------------------------------------------------

STATE_COLOURS: dict[str, tuple[int, int, int]] = {
    "flying": (30, 170, 70),
    "landed": (130, 130, 130),
    "lost": (255, 150, 0),
    "crashed": (220, 30, 30),
    "killed": (160, 60, 210),
}
PATTERN_COLOUR = (40, 110, 230)
UNOCCUPIED_COLOUR = (120, 170, 255)
OBSTACLE_COLOUR = (90, 90, 90)
PREDICTION_COLOUR = (230, 120, 40)
LINK_COLOUR = (185, 185, 185)
ARENA_COLOUR = (60, 60, 60)


def _dim(colour: tuple[int, int, int], towards: int = 255, amount: float = 0.45) -> tuple[int, int, int]:
    return tuple(int(c + (towards - c) * amount) for c in colour)  # type: ignore[return-value]


# --- the world --------------------------------------------------------------------------------------

def arena_outline(box: tuple[float, float, float, float], floor: float,
                  ceiling: float) -> list[tuple[str, rr.LineStrips3D]]:
    """The flight volume's edges: the floor rectangle (ARENA_FLOOR), and the ceiling rectangle with the
    four vertical edges (ARENA_WALLS)."""
    x0, y0, x1, y1 = box
    corners = [(x0, y0), (x1, y0), (x1, y1), (x0, y1), (x0, y0)]
    walls = [[(x, y, ceiling) for x, y in corners]] + [[(x, y, floor), (x, y, ceiling)] for x, y in corners[:4]]
    style = dict(colors=ARENA_COLOUR, radii=rr.Radius.ui_points(1.0))
    return [(ARENA_FLOOR, rr.LineStrips3D([[(x, y, floor) for x, y in corners]], **style)),
            (ARENA_WALLS, rr.LineStrips3D(walls, **style))]


def static_obstacles(mission: Mission) -> rr.Cylinders3D | None:
    """The mission's static obstacles as vertical cylinders from floor to ceiling (None if there are none)."""
    obstacles = mission.obstacles.static
    if not obstacles:
        return None
    floor, ceiling = mission.arena.floor, mission.arena.ceiling
    return rr.Cylinders3D(
        lengths=[ceiling - floor] * len(obstacles), radii=[o.radius for o in obstacles],
        centers=[(o.centre[0], o.centre[1], (floor + ceiling) / 2) for o in obstacles],
        colors=OBSTACLE_COLOUR, labels=[o.name or f"static {i}" for i, o in enumerate(obstacles)],
        fill_mode="MajorWireframe")


def drone_point(name: str, position: Sequence[float], status: str, radius: float) -> rr.Points3D:
    """One drone: a ball of the agent radius coloured by its status (STATE_COLOURS), labelled with its name."""
    return rr.Points3D([position], radii=[radius], colors=[STATE_COLOURS[status]], labels=[name], show_labels=True)


def drone_recolour(status: str) -> rr.Points3D:
    """A partial update of a drone's entity: only its colour changes (an event changed its status)."""
    return rr.Points3D.from_fields(colors=[STATE_COLOURS[status]])


def plan_strip(plan: Plan, status: str) -> rr.LineStrips3D:
    """The drone's planned trajectory [H+1, 3] (paper: the shared predicted trajectory) as one strip."""
    return rr.LineStrips3D([plan.trajectory], colors=[_dim(STATE_COLOURS[status])], radii=rr.Radius.ui_points(1.5))


PREDICTION_RINGS = 4  # ellipses drawn per obstacle: now and evenly along the horizon up to its end


def obstacle_tracks(tracks: ObstacleTracks, steps: int, dt_s: float, z: float) -> list[tuple[str, rr.AsComponents]]:
    """Each tracked obstacle: its disc at height z; its predicted mean path over the horizon; and the
    2-sigma ellipses, grown by its radius, of that prediction (geometry.predict_tracks) at
    PREDICTION_RINGS steps from now to the horizon's end, fading with time."""
    means, covs = geometry.predict_tracks(tracks.tracks, steps, dt_s)
    shown = np.unique(np.linspace(0, steps, PREDICTION_RINGS).round().astype(int))
    out: list[tuple[str, rr.AsComponents]] = []
    for j, track in enumerate(tracks.tracks):
        path = obstacle_path(track.id)
        out.append((path, rr.Points3D([(*track.position, z)], radii=[track.radius], colors=[OBSTACLE_COLOUR],
                                      labels=[track.id], show_labels=True)))
        strips = [np.column_stack((means[j], np.full(steps + 1, z)))]
        strips += [np.column_stack((geometry.ellipse(means[j, k], covs[j, k], pad=track.radius),
                                    np.full(geometry.ELLIPSE_SEGMENTS + 1, z))) for k in shown]
        fade = [PREDICTION_COLOUR] + [_dim(PREDICTION_COLOUR, amount=0.6 * k / max(1, steps)) for k in shown]
        out.append((f"{path}/prediction", rr.LineStrips3D(strips, colors=fade, radii=rr.Radius.ui_points(1.25))))
    return out


def pattern_outline(lines: Sequence[np.ndarray], z: float) -> rr.LineStrips3D:
    """A pattern's boundary polylines [K, 2] drawn at height z."""
    return rr.LineStrips3D([np.column_stack((line, np.full(len(line), z))) for line in lines],
                           colors=PATTERN_COLOUR, radii=rr.Radius.ui_points(2.5))


def unoccupied_points(cells: np.ndarray, z: float, spacing: float) -> rr.Points3D:
    """The pattern's unoccupied cells [K, 2] (what attracts the planners) as small dots at height z."""
    return rr.Points3D(np.column_stack((cells, np.full(len(cells), z))), radii=spacing / 4, colors=UNOCCUPIED_COLOUR)


def links(positions: np.ndarray, pairs: Sequence[tuple[int, int]]) -> rr.LineStrips3D:
    """Neighbour links between drones [N, 3] for the index pairs given."""
    return rr.LineStrips3D([[positions[i], positions[j]] for i, j in pairs], colors=LINK_COLOUR,
                           radii=rr.Radius.ui_points(0.5))


# --- text log ---------------------------------------------------------------------------------------

_EVENT_LEVELS = {
    "emergency": rr.TextLogLevel.CRITICAL,
    "crash": rr.TextLogLevel.ERROR,
    "kill": rr.TextLogLevel.WARN,
    "watchdog": rr.TextLogLevel.WARN,
    "tracking_lost": rr.TextLogLevel.WARN,
    "worker_lost": rr.TextLogLevel.WARN,
    "drone_lost": rr.TextLogLevel.WARN,
    "planner_slow": rr.TextLogLevel.WARN,
    "tick_timeout": rr.TextLogLevel.WARN,
    "geofence": rr.TextLogLevel.WARN,
    "workers_missing": rr.TextLogLevel.WARN,
    "land": rr.TextLogLevel.WARN,
    "link_error": rr.TextLogLevel.WARN,
}


def event_text(event: Event) -> rr.TextLog:
    """A gs/events payload as a log line '[kind] drone: message (source)', levelled by kind."""
    who = f" {event.drone}:" if event.drone else ""
    return rr.TextLog(f"[{event.kind}]{who} {event.message} ({event.source})",
                      level=_EVENT_LEVELS.get(event.kind, rr.TextLogLevel.INFO))


def phase_text(phase: PhaseUpdate) -> rr.TextLog:
    """A mission/phase payload as 'phase 2/4 "E" started (ends: converged)'."""
    return rr.TextLog(f'phase {phase.index + 1}/{phase.phases} "{phase.name}" started (ends: {phase.trigger})',
                      level=rr.TextLogLevel.INFO)


def dropped_text(new: int, total: int) -> rr.TextLog:
    return rr.TextLog(f"dashboard is behind: dropped {new} frames (total {total}); the mission is not affected",
                      level=rr.TextLogLevel.WARN)
