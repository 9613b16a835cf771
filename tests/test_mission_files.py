"""The shipped missions validate and say what the runtime experiments need (shared/EVALUATION.md)."""

from __future__ import annotations

import math
import subprocess
import sys
from pathlib import Path

import pytest

from groundstation.mission import ConvergedTrigger, TimeoutTrigger, WaypointTrigger, load_mission

ROOT = Path(__file__).resolve().parents[1]
MISSIONS = sorted((ROOT / "mission_files").glob("*.yaml"))
GS = Path(sys.executable).parent / "gs"


def test_the_runtime_missions_are_all_there():
    assert {p.stem for p in MISSIONS} >= {"aero", "self_healing", "crossing", "gate", "demo"}


@pytest.mark.parametrize("path", MISSIONS, ids=lambda p: p.stem)
def test_mission_loads_with_crazyswarm_uris_and_safe_starts(path: Path):
    m = load_mission(path)
    assert m.source == str(path) and m.drones
    for robot in m.drones:
        uri = robot.radio_uri  # parsed by the radio drivers' own parser
        assert str(uri) == robot.uri
        assert robot.uri.startswith(f"radio://{uri.dongle}/{uri.channel}/{uri.datarate}/E7E7E7E7")
    positions = [r.initial_position[:2] for r in m.drones]
    assert min(math.dist(a, b) for i, a in enumerate(positions) for b in positions[:i]) >= 0.4


def test_aero_forms_a_e_r_o_after_convergence_from_a_circle():
    m = load_mission(ROOT / "mission_files/aero.yaml")
    assert len(m.drones) == 15
    assert [p.name for p in m.phases] == ["A", "E", "R", "O"]
    assert all(isinstance(p.trigger, ConvergedTrigger) for p in m.phases)
    radii = {round(math.hypot(*r.initial_position[:2]), 2) for r in m.drones}
    assert radii == {2.2}


def test_self_healing_lands_four_of_fifteen_at_7_5_s():
    m = load_mission(ROOT / "mission_files/self_healing.yaml")
    assert len(m.drones) == 15 and m.phases[0].pattern == "A"
    (event,) = m.events
    assert (event.at_s, len(event.kill), event.mode) == (7.5, 4, "land")
    assert isinstance(m.phases[0].trigger, TimeoutTrigger) and m.phases[0].trigger.after_s > 7.5


def test_crossing_has_two_isolated_groups_of_six_that_swap_corners():
    m = load_mission(ROOT / "mission_files/crossing.yaml")
    assert m.group_names == ("red", "blue")
    assert len(m.group_members("red")) == len(m.group_members("blue")) == 6
    assert m.arena.box == (-2.5, -2.5, 2.5, 2.5)
    form, cross = m.phases
    for group in ("red", "blue"):
        start, end = form.for_group(group).centre, cross.for_group(group).centre
        assert start == tuple(-c for c in end)
        members = [m.robots[n].initial_position[:2] for n in m.group_members(group)]
        assert all(math.dist(p, start) < 1.0 for p in members)  # each group starts at its own corner


def test_gate_flies_a_triangle_through_posts_5_m_apart_between_moving_obstacles():
    m = load_mission(ROOT / "mission_files/gate.yaml")
    assert len(m.drones) == 4
    north = [o for o in m.obstacles.static if o.centre[1] > 0]
    south = [o for o in m.obstacles.static if o.centre[1] < 0]
    inner_gap = min(o.centre[1] - o.radius for o in north) - max(o.centre[1] + o.radius for o in south)
    assert inner_gap == pytest.approx(5.0)
    through = m.phases[-1]
    assert isinstance(through.trigger, WaypointTrigger) and through.path[0][0] < 0 < through.path[-1][0]
    sides = sorted(o.centre[0] for o in m.obstacles.dynamic)
    assert sides[0] < 0 < sides[-1]  # one on the entry side, one on the exit side


def test_demo_is_six_drones_and_two_short_phases():
    m = load_mission(ROOT / "mission_files/demo.yaml")
    assert len(m.drones) == 6 and len(m.phases) == 2
    assert all(p.timeout_s is not None and p.timeout_s <= 30 for p in m.phases)


def test_gs_validate_accepts_every_shipped_mission():
    """The real CLI in a subprocess: exit 0 and one summary paragraph per mission."""
    result = subprocess.run([str(GS), "validate", *map(str, MISSIONS)], capture_output=True, text=True, timeout=120)
    assert result.returncode == 0, result.stderr
    lines = [line for line in result.stdout.splitlines() if line.strip()]
    assert len(lines) == len(MISSIONS)
    for path, line in zip(MISSIONS, lines):
        assert line.startswith(f"{path.stem} ({path}) is valid:")
