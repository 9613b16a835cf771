"""The dashboard's layout: what the viewer shows when it opens (docs/dashboard.md, "Panels").

    | Top-down (3D view from above) | 3D view            | Formation (coverage, uniformity, score)   |
    |                               |                    | Min separation                             |
    |                               | Events (text log)  | Swarm | Planner | Radio | Dashboard (tabs) |

Both spatial views show /world; the top-down one looks straight down at the arena from above.
The time panel opens on the sim_time timeline (the mission clock), following the newest data.
"""

from __future__ import annotations

import math

import rerun.blueprint as rrb

from groundstation.dashboard.settings import DrawSettings

SIM_TIME = "sim_time"
_FOV_Y = math.radians(55.0)  # the viewer's default vertical field of view, approximately


def _top_down_eye(settings: DrawSettings) -> rrb.EyeControls3D:
    x0, y0, x1, y1 = settings.arena
    cx, cy = (x0 + x1) / 2, (y0 + y1) / 2
    extent = max(x1 - x0, y1 - y0)
    height = settings.ceiling + 1.25 * extent / (2 * math.tan(_FOV_Y / 2))
    return rrb.EyeControls3D(position=(cx, cy, height), look_target=(cx, cy, settings.floor), eye_up=(0.0, 1.0, 0.0))


def _oblique_eye(settings: DrawSettings) -> rrb.EyeControls3D:
    x0, y0, x1, y1 = settings.arena
    cx, cy = (x0 + x1) / 2, (y0 + y1) / 2
    extent = max(x1 - x0, y1 - y0)
    return rrb.EyeControls3D(position=(cx - 0.55 * extent, cy - 1.15 * extent, settings.ceiling + 0.6 * extent),
                             look_target=(cx, cy, settings.floor + 0.5), eye_up=(0.0, 0.0, 1.0))


def build_blueprint(settings: DrawSettings | None = None) -> rrb.Blueprint:
    """The default blueprint, its cameras framed on settings.arena (DrawSettings.from_mission)."""
    settings = settings or DrawSettings()
    top_down = rrb.Spatial3DView(origin="/world", contents=["$origin/**", "- /world/arena/walls"], name="Top-down",
                                 eye_controls=_top_down_eye(settings), line_grid=rrb.LineGrid3D(visible=False))
    oblique = rrb.Spatial3DView(origin="/world", name="3D", eye_controls=_oblique_eye(settings))
    formation = rrb.TimeSeriesView(origin="/telemetry/formation", name="Formation",
                                   axis_y=rrb.ScalarAxis(range=(0.0, 1.05)))
    separation = rrb.TimeSeriesView(origin="/telemetry/safety", name="Min separation (m)")
    swarm = rrb.TimeSeriesView(origin="/telemetry/swarm", name="Swarm")
    planner = rrb.TimeSeriesView(origin="/telemetry", contents=["/telemetry/planner/**", "/telemetry/workers/**"],
                                 name="Planner")
    radio = rrb.TimeSeriesView(origin="/telemetry/radio", name="Radio")
    dashboard = rrb.TimeSeriesView(origin="/telemetry/dashboard", name="Dashboard")
    events = rrb.TextLogView(origin="/log", name="Events",
                             columns=rrb.TextLogColumns(text_log_columns=["LogLevel", "Body"]))
    return rrb.Blueprint(
        rrb.Horizontal(
            top_down,
            rrb.Vertical(oblique, events, row_shares=[3, 2]),
            rrb.Vertical(formation, separation, rrb.Tabs(swarm, planner, radio, dashboard), row_shares=[1, 1, 1]),
            column_shares=[4, 3, 3],
        ),
        rrb.TimePanel(timeline=SIM_TIME, state="collapsed", play_state="Following"),
        rrb.BlueprintPanel(state="hidden"),
        rrb.SelectionPanel(state="hidden"),
    )
