"""Assertions on a dashboard recording (.rrd), reusable by any test that records one: the synthetic
bus run (tests/test_dashboard_bus.py), and a real one (`gs launch MISSION --headless --record run.rrd`,
tests/test_dashboard_launch_record.py).

    from dashboard_rrd import assert_dashboard_recording
    rrd = read_rrd(path)
    assert_dashboard_recording(rrd, drones=["cf1", ...], states=published_states, phases=["A", "E"])

`states` is what was published: one {drone: DroneState} per frame (or any iterable of DroneState).
"""

from __future__ import annotations

from collections.abc import Iterable, Mapping, Sequence

import numpy as np

from groundstation.bus.payloads import DroneState
from groundstation.dashboard import scene
from groundstation.dashboard.rrd import RrdContents

WORLD_ENTITIES = ("world", scene.ARENA_FLOOR, scene.ARENA_WALLS)
TELEMETRY_ENTITIES = (scene.MIN_SEPARATION, scene.AGENTS_ALIVE, scene.DROPPED_FRAMES,
                      *(scene.status_count_path(s) for s in scene.STATE_COLOURS))


def _flatten(states: Iterable[Mapping[str, DroneState]] | Iterable[DroneState]) -> list[DroneState]:
    out: list[DroneState] = []
    for item in states:
        out.extend(item.values() if isinstance(item, Mapping) else [item])
    return out


def assert_entities(rrd: RrdContents, drones: Sequence[str], *, plans: bool = True) -> None:
    """The world, every drone (and its plan), the pattern, the event log and the core telemetry are there."""
    expected = set(WORLD_ENTITIES) | set(TELEMETRY_ENTITIES) | {scene.LOG_PHASE, scene.LINKS}
    expected |= {scene.drone_path(d) for d in drones}
    if plans:
        expected |= {scene.plan_path(d) for d in drones}
    missing = sorted(expected - rrd.entity_paths)
    assert not missing, f"missing entities {missing}; recorded: {sorted(rrd.entity_paths)}"
    assert any(e.startswith("world/pattern/") and e.endswith("/boundary") for e in rrd.entity_paths), \
        "no pattern boundary (world/pattern/<group>/boundary)"
    assert any(e.startswith("telemetry/formation/") for e in rrd.entity_paths), "no formation metrics"
    assert rrd.has_blueprint, "the recording carries no blueprint"


def assert_frames_per_drone(rrd: RrdContents, states: Iterable[Mapping[str, DroneState]] | Iterable[DroneState],
                            *, until_s: float | None = None) -> None:
    """Each drone's entity has exactly one position per published state, at the states' stamps (with
    until_s: those stamped up to until_s s, for a recording and a subscriber that stopped at other times)."""
    by_drone: dict[str, list[float]] = {}
    for state in _flatten(states):
        if until_s is None or state.stamp_s <= until_s:
            by_drone.setdefault(state.drone, []).append(state.stamp_s)
    for drone, stamps in by_drone.items():
        logged = [t for t, _ in rrd.points(scene.drone_path(drone)) if until_s is None or t <= until_s]
        assert len(logged) == len(stamps), f"{drone}: {len(logged)} frames logged, {len(stamps)} published"
        assert np.allclose(logged, sorted(stamps), atol=1e-6), f"{drone}: logged at {logged[:5]}..., published at {stamps[:5]}..."


def assert_position_at(rrd: RrdContents, state: DroneState, atol: float = 1e-5) -> None:
    """The drone's logged position at state.stamp_s equals the published one (float32 in the recording)."""
    rows = [(t, p) for t, p in rrd.points(scene.drone_path(state.drone)) if t is not None and abs(t - state.stamp_s) < 1e-6]
    assert rows, f"{state.drone}: nothing logged at sim_time {state.stamp_s}"
    for _, positions in rows:
        assert np.allclose(positions[0], state.position, atol=atol), \
            f"{state.drone} at {state.stamp_s}: logged {positions[0]}, published {state.position}"


def assert_phases(rrd: RrdContents, phases: Sequence[tuple[float, str]]) -> None:
    """Every phase change (started_s, name) is in log/phase at its time, in order."""
    logged = [(t, text) for t, _, _, text in rrd.texts(scene.LOG_PHASE)]
    assert len(logged) == len(phases), f"phase log {logged}, expected {phases}"
    for (t, text), (start, name) in zip(logged, phases):
        assert t is not None and abs(t - start) < 1e-6 and f'"{name}"' in text, f"logged {(t, text)}, expected {(start, name)}"


def assert_dashboard_recording(rrd: RrdContents, drones: Sequence[str],
                               states: Iterable[Mapping[str, DroneState]] | Iterable[DroneState],
                               phases: Sequence[tuple[float, str]], *, plans: bool = True) -> None:
    """All of the above; every published state is checked against the recording."""
    all_states = _flatten(states)
    assert_entities(rrd, drones, plans=plans)
    assert_frames_per_drone(rrd, all_states)
    for state in all_states:
        assert_position_at(rrd, state)
    assert_phases(rrd, phases)
