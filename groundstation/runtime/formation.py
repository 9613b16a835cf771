"""The pattern each group forms, at any time, and how well the swarm forms it.

The sequencer turns a mission phase into one `GroupPattern` per group (mission/pattern); every
worker and the sequencer itself turn a `GroupPattern` back into the region of the plane at a
mission time with `region_at`, so that planners and metrics use the same region:

    base     = build_pattern(desc)                        desc already sized for reference_agents
    region_t = base.scaled(s).translated(centre_at(t))   s = sqrt(N / N_ref) (elastic sizing)

Metrics are EVALUATION.md's, taken with groundstation.metrics against the current (elastically
scaled, moved) region over the drones that are in the swarm now.
"""

from __future__ import annotations

import json
import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from functools import lru_cache
from typing import Any

import numpy as np
import torch

from groundstation.bus.payloads import GroupPattern, PatternUpdate, PayloadError
from groundstation.errors import InputError
from groundstation.metrics import formation_metrics
from groundstation.mission import Mission
from groundstation.patterns import Pattern, build_pattern

METRIC_SPACING = 0.05  # m, the coverage lattice of EVALUATION.md
SIZING_KEYS = ("size", "area", "scale")
HOLD_DIAMETER_M = 0.3  # the disc each drone holds in before landing
LOW_HOVER_M = 0.05  # a planned descent goes down to this height above the floor; then the motors stop


def sized_description(desc: Mapping[str, Any] | str, agents: int, area_per_agent: float) -> dict[str, Any]:
    """The description as a mapping that no longer depends on the number of agents.

    A top-level description with neither size, area nor scale is sized to agents x area_per_agent m^2
    (EVALUATION.md, Pattern sizing), exactly as mission validation built it; the others are kept as given.
    """
    mapping = {"name": desc} if isinstance(desc, str) else dict(desc)
    if not any(key in mapping for key in SIZING_KEYS):
        mapping["area"] = agents * area_per_agent
    return mapping


def group_pattern(mission: Mission, phase_index: int, group: str, agents: int, start_s: float) -> GroupPattern:
    """What `group` forms in phase `phase_index` with `agents` of its drones in the swarm, from mission time start_s."""
    phase = mission.phases[phase_index].for_group(group)
    reference = len(mission.group_members(group))
    path = np.asarray(phase.path if phase.path is not None else np.zeros((0, 2)), dtype=np.float64).reshape(-1, 2)
    centre = path[0] if len(path) else np.asarray(phase.centre if phase.centre is not None else (0.0, 0.0))
    return GroupPattern(
        desc=sized_description(phase.pattern, reference, mission.area_per_agent),
        centre=centre,
        scale=math.sqrt(max(agents, 1) / reference),
        agents=agents,
        reference_agents=reference,
        path=path,
        speed=float(phase.speed or 0.0),
        start_s=start_s,
    )


def pattern_update(mission: Mission, phase_index: int, agents: Mapping[str, int], start_s: float,
                   stamp_s: float) -> PatternUpdate:
    """mission/pattern for phase `phase_index`: every group's pattern, sized for agents[group] drones in the swarm."""
    return PatternUpdate(
        phase_index=phase_index,
        phase_name=mission.phases[phase_index].name,
        stamp_s=stamp_s,
        groups={g: group_pattern(mission, phase_index, g, agents.get(g, 0), start_s) for g in mission.group_names},
    )


def hold_update(positions: Mapping[str, Mapping[str, Sequence[float]]], phase_index: int, stamp_s: float,
                height: float | None = None) -> PatternUpdate:
    """mission/pattern that keeps the swarm where it is (before landing): each group's region is the union
    of small discs, one around each of its drones (group -> drone -> position [2+] m); height: where the
    drones descend to meanwhile (None: they stay at the flight height).

    Every grid point of such a region lies within r_occupy of a drone, so nothing is unoccupied and the
    attraction vanishes; the boundary term keeps each drone in its disc and the collision terms stay on,
    so the planners keep the drones apart while they descend. A drone released to the high-level
    commander while moving overshoots its release point unplanned, which is what this avoids.
    """
    groups = {}
    for group, members in positions.items():
        discs = [{"name": "circle", "size": HOLD_DIAMETER_M, "centre": [float(p[0]), float(p[1])]}
                 for p in members.values()]
        if discs:
            groups[group] = GroupPattern(desc={"union": discs, "scale": 1.0}, centre=(0.0, 0.0), scale=1.0,
                                         agents=len(discs), reference_agents=len(discs), path=np.zeros((0, 2)),
                                         speed=0.0, start_s=stamp_s, height=height)
    return PatternUpdate(phase_index=phase_index, phase_name="hold", stamp_s=stamp_s, groups=groups)


@lru_cache(maxsize=64)
def _base(desc_json: str) -> Pattern:
    return build_pattern(json.loads(desc_json), where="mission/pattern.desc")


def base_pattern(group: GroupPattern) -> Pattern:
    """The group's pattern in its own frame, built once per description (sizing a pattern is costly)."""
    return _base(json.dumps(group.desc, sort_keys=True))


MIN_EXTENT_M = 0.01


def check_update(update: PatternUpdate, arena: tuple[float, float, float, float]) -> None:
    """PayloadError unless every group's pattern builds and stays near the arena (xmin, ymin, xmax, ymax): the
    arena grown by its own size on every side must hold the scaled pattern at its centre and along its path.
    A worker samples the region on a grid, so a pattern kilometres wide would take all of its memory, and one
    under MIN_EXTENT_M across has no area to attract drones to (its density is not finite)."""
    xmin, ymin, xmax, ymax = arena
    width, depth = xmax - xmin, ymax - ymin
    for name, group in update.groups.items():
        where = f"PatternUpdate.groups.{name}"
        try:
            bx0, by0, bx1, by1 = base_pattern(group).scaled(group.scale).bounds
        except (InputError, ValueError) as exc:
            raise PayloadError(f"{where}: {exc}") from None
        if max(bx1 - bx0, by1 - by0) < MIN_EXTENT_M:
            raise PayloadError(f"{where}: the pattern is {max(bx1 - bx0, by1 - by0):g} m across, under "
                               f"{MIN_EXTENT_M:g} m")
        places = np.vstack([np.asarray(group.centre)[None], np.asarray(group.path).reshape(-1, 2)])
        (lx, ly), (hx, hy) = places.min(axis=0) + (bx0, by0), places.max(axis=0) + (bx1, by1)
        if lx < xmin - width or ly < ymin - depth or hx > xmax + width or hy > ymax + depth:
            raise PayloadError(f"{where}: the pattern spans ({lx:g}, {ly:g}) to ({hx:g}, {hy:g}) m, far outside the "
                               f"arena ({xmin:g}, {ymin:g}) to ({xmax:g}, {ymax:g}) m")


def centre_at(group: GroupPattern, t_s: float) -> tuple[float, float]:
    """Where the pattern's origin sits at mission time t_s, m.

    Static (empty path): `centre`. Moving: speed x (t_s - start_s) metres along the path polyline,
    held at the first point before start_s and at the last one after the end.
    """
    path = np.asarray(group.path)
    if len(path) == 0:
        return float(group.centre[0]), float(group.centre[1])
    travelled = max(0.0, group.speed * (t_s - group.start_s))
    for a, b in zip(path[:-1], path[1:]):
        leg = float(np.linalg.norm(b - a))
        if travelled <= leg and leg > 0:
            x, y = a + (b - a) * (travelled / leg)
            return float(x), float(y)
        travelled -= leg
    return float(path[-1][0]), float(path[-1][1])


def path_end_s(group: GroupPattern) -> float | None:
    """Mission time at which a moving pattern reaches the end of its path (None when it does not move)."""
    path = np.asarray(group.path)
    if len(path) < 2 or group.speed <= 0:
        return None
    return group.start_s + float(np.linalg.norm(np.diff(path, axis=0), axis=1).sum()) / group.speed


def region_at(group: GroupPattern, t_s: float) -> Pattern:
    """The region the group must form at mission time t_s: the base scaled by s about its origin, then placed."""
    return base_pattern(group).scaled(group.scale).translated(centre_at(group, t_s))


@dataclass(frozen=True)
class FormationFigures:
    """How well `agents` drones form a region: the fractions of EVALUATION.md (uniformity None below 2 agents)."""

    coverage: float
    uniformity: float | None
    pattern_score: float
    agents: int


def group_figures(positions: Sequence[Sequence[float]] | np.ndarray, group: GroupPattern,
                  t_s: float) -> FormationFigures:
    """formation_figures of positions [N, 2 or 3] m against the group's region at mission time t_s, taken in
    the pattern's own frame (positions minus centre_at(t_s)): the metric lattice then depends only on the
    pattern and its scale, so it is built once per phase (and per rescale) even while the pattern moves."""
    points = np.asarray(positions, dtype=np.float64)
    if points.size:
        points = points.reshape(len(points), -1)[:, :2] - np.asarray(centre_at(group, t_s))
    return formation_figures(points, base_pattern(group).scaled(group.scale))


def full_size_update(mission: Mission, phase_index: int, start_s: float) -> PatternUpdate:
    """mission/pattern of phase `phase_index` with every drone of the mission in the swarm (what the phase
    starts with when nobody was lost before it)."""
    everyone = {g: len(mission.group_members(g)) for g in mission.group_names}
    return pattern_update(mission, phase_index, everyone, start_s, start_s)


def warm_metrics(mission: Mission) -> None:
    """Build the metric lattice of every phase's full-size pattern now (hundreds of ms each), so that a
    phase start does not stall the process that measures it."""
    for index in range(len(mission.phases)):
        update = full_size_update(mission, index, 0.0)
        for group in update.groups.values():
            group_figures(np.zeros((1, 2)), group, 0.0)


def formation_figures(positions: Sequence[Sequence[float]] | np.ndarray, region: Pattern) -> FormationFigures:
    """Coverage, uniformity and pattern score of positions [N, 2 or 3] m (z ignored) against `region`."""
    points = np.asarray(positions, dtype=np.float64)
    if points.size == 0:
        return FormationFigures(coverage=0.0, uniformity=None, pattern_score=0.0, agents=0)
    xy = torch.as_tensor(points.reshape(len(points), -1)[:, :2])
    m = formation_metrics(xy, region, spacing=METRIC_SPACING)
    uniformity = float(m["uniformity"])
    return FormationFigures(coverage=float(m["coverage"]), uniformity=None if math.isnan(uniformity) else uniformity,
                            pattern_score=float(m["pattern_score"]), agents=int(xy.shape[0]))
