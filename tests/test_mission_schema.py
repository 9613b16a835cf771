"""The mission schema on small texts: defaults, derived values, group overrides, error locations."""

from __future__ import annotations

import dataclasses

import pytest

from groundstation.bus import keys
from groundstation.mission import MissionError, load_mission_text
from groundstation.mission.declarative import SchemaError, build, format_path, parse_path
from groundstation.mission.schema import Clock, Phase
from groundstation.mission.summary import describe

MINIMAL = """\
name: tiny
arena: {size: [4, 4]}
robots:
  cf2: {uri: radio://0/80/2M/E7E7E7E702, initial_position: [1, 0, 0]}
  cf1: {uri: radio://1/90/1M/E7E7E7E701, initial_position: [0, 0, 0]}
  cf9: {uri: radio://0/80/2M/E7E7E7E702, initial_position: [0, 0, 0], enabled: false}
phases:
  - {name: one, pattern: circle}
"""


def test_a_minimal_mission_gets_every_default():
    m = load_mission_text(MINIMAL, source="tiny.yaml")
    assert m.source == "tiny.yaml" and m.description == ""
    assert m.clock == Clock() and m.clock.dt_s == pytest.approx(0.1)
    assert (m.drivers.sim, m.drivers.radio.driver, m.drivers.mocap.source, m.drivers.mocap.rate_hz) == (True, "mock", "sim", 120.0)
    assert m.arena.box == (-2.0, -2.0, 2.0, 2.0) and (m.arena.floor, m.arena.ceiling) == (0.0, 2.5)
    assert m.area_per_agent == 0.6 and m.takeoff.height == 1.0 and m.workers.on_death == "land"
    assert m.phases[0].trigger.type == "converged" and m.phases[0].timeout_s is None
    assert m.planner == {"dt": pytest.approx(0.1)} and m.events == () and m.obstacles.static == ()  # one cycle


def test_disabled_robots_are_out_and_mission_order_numbers_the_udp_ports():
    m = load_mission_text(MINIMAL)
    assert m.drone_names == ("cf2", "cf1")  # file order, not sorted; cf9 is disabled (its duplicate URI is fine)
    assert [m.udp_port(n) for n in m.drone_names] == [19850, 19851]
    assert m.group_names == (keys.DEFAULT_GROUP,) and m.group_members(keys.DEFAULT_GROUP) == ("cf2", "cf1")


def test_radios_default_to_one_per_dongle_with_the_uris_channel_and_datarate():
    m = load_mission_text(MINIMAL)
    assert [(r.id, r.channel, r.datarate) for r in m.drivers.radio.radios] == [(0, 80, "2M"), (1, 90, "1M")]


def test_mission_is_immutable():
    m = load_mission_text(MINIMAL)
    with pytest.raises(dataclasses.FrozenInstanceError):
        m.name = "other"  # type: ignore[misc]


def test_group_changes_replace_the_phases_pattern_centre_path_and_speed():
    phase = build(Phase, {"name": "p", "pattern": "circle", "path": [[0, 0], [1, 0]], "speed": 0.2,
                          "groups": {"red": {"centre": [1, 1]}, "blue": {"pattern": "square", "speed": 0.5}}})
    red, blue, green = phase.for_group("red"), phase.for_group("blue"), phase.for_group("green")
    assert (red.pattern, red.centre, red.path, red.speed) == ("circle", (1.0, 1.0), None, 0.2)
    assert (blue.pattern, blue.centre, blue.path, blue.speed) == ("square", None, ((0.0, 0.0), (1.0, 0.0)), 0.5)
    assert (green.pattern, green.path) == ("circle", ((0.0, 0.0), (1.0, 0.0)))


def test_errors_point_at_the_line_and_column_of_the_field():
    text = MINIMAL.replace("initial_position: [1, 0, 0]", "initial_position: [1, 0, -1]")
    with pytest.raises(MissionError) as info:
        load_mission_text(text, source="tiny.yaml")
    err = info.value
    assert (err.file, err.where, err.line, err.column) == ("tiny.yaml", "robots.cf2.initial_position", 4, 42)
    assert str(err).startswith("tiny.yaml:4:42: robots.cf2.initial_position: expected a point inside the arena")


def test_duplicate_keys_are_refused_at_any_depth():
    text = MINIMAL.replace("pattern: circle}", "pattern: circle, name: two}")
    with pytest.raises(MissionError, match=r"tiny.yaml:8:\d+: phases\[0\]\.name: duplicate key 'name'"):
        load_mission_text(text, source="tiny.yaml")


def test_unknown_keys_name_the_allowed_ones_and_a_close_match():
    with pytest.raises(SchemaError) as info:
        build(Clock, {"planer_hz": 10})
    assert info.value.path == ("planer_hz",)
    assert "did you mean 'planner_hz'?" in info.value.message
    assert "allowed keys: mode, planner_hz, physics_hz, tick_timeout_s" in info.value.message


def test_integers_are_not_floats_and_booleans_are_not_numbers():
    with pytest.raises(MissionError, match="workers.lease_ms: expected a whole number, found 2.5"):
        load_mission_text(MINIMAL + "workers: {lease_ms: 2.5}\n")
    with pytest.raises(MissionError, match="clock.physics_hz: expected a number, found false"):
        load_mission_text(MINIMAL + "clock: {physics_hz: false}\n")


def test_paths_format_and_parse_back():
    path = ("phases", 2, "groups", "red", "path", 1)
    assert format_path(path) == "phases[2].groups.red.path[1]"
    assert parse_path(format_path(path)) == path


def test_dynamic_obstacle_speed_gives_its_angular_frequency():
    m = load_mission_text(MINIMAL + "obstacles:\n  dynamic: [{centre: [0, 1], radius: 0.2, amplitude: 0.5, speed: 1.0}]\n")
    (ob,) = m.obstacles.dynamic
    assert ob.angular_frequency == pytest.approx(2.0)


def test_planner_section_goes_to_the_planner_config():
    from groundstation.planner import PlannerConfig

    m = load_mission_text(MINIMAL + "planner: {samples: 256, collision: {potential: cvar, alpha: 0.7}}\n")
    cfg = PlannerConfig.from_mapping(m.planner, where="planner")
    assert cfg.samples == 256 and cfg.collision.alpha == 0.7
    with pytest.raises(MissionError, match=r"planner\.collision\.potential"):
        load_mission_text(MINIMAL + "planner: {collision: {potential: telepathy}}\n")


def test_summary_is_one_paragraph_naming_drones_phases_and_clock():
    text = describe(load_mission_text(MINIMAL, source="tiny.yaml"))
    assert "\n" not in text
    assert text.startswith("tiny (tiny.yaml) is valid: 2 drones in 1 group on 2 radios (mock)")
    assert "lockstep clock, planner 10 Hz" in text and "1 phase: one (converged)" in text


def test_a_phase_s_own_gains_are_kept_as_written_and_named_in_the_summary():
    text = MINIMAL.replace("  - {name: one, pattern: circle}\n", "  - {name: one, pattern: circle}\n"
                           "  - {name: two, pattern: square, planner: {repulsion: {gain: 3}, boundary: {margin: 0.2}}}\n")
    m = load_mission_text(text, source="tiny.yaml")
    assert m.phases[0].planner == {} and m.phases[1].planner == {"repulsion": {"gain": 3}, "boundary": {"margin": 0.2}}
    assert "2 phases: one (converged), two (converged, own repulsion.gain, boundary.margin)" in describe(m)


def test_a_pattern_is_refused_as_too_small_only_when_no_arrangement_holds_its_drones():
    from groundstation.mission.checks import packing_bound

    # four drones at the corners of a 0.45 m square are 0.45 m apart, beyond the 0.4 m collision distance
    assert packing_bound(0.45, 0.45, 0.4) >= 4 and packing_bound(0.3, 0.3, 0.4) < 4
    four = MINIMAL.replace("  cf9:", "  cf3: {uri: radio://0/80/2M/E7E7E7E703, initial_position: [-1, 0, 0]}\n"
                                     "  cf4: {uri: radio://0/80/2M/E7E7E7E704, initial_position: [0, 1, 0]}\n  cf9:")
    assert len(load_mission_text(four.replace("pattern: circle", "pattern: {name: square, size: 0.45}")).drones) == 4
    with pytest.raises(MissionError) as refused:
        load_mission_text(four.replace("pattern: circle", "pattern: {name: square, size: 0.3}"))
    assert refused.value.where == "phases[0].pattern" and "at most 3 fit" in str(refused.value)


def test_the_plan_step_is_one_planning_cycle_unless_written():
    fast = load_mission_text(MINIMAL.replace("arena: {size: [4, 4]}", "arena: {size: [4, 4]}\nclock: {planner_hz: 20}"))
    assert fast.planner["dt"] == pytest.approx(0.05)
    written = load_mission_text(MINIMAL.replace("phases:", "planner: {dt: 0.1}\nphases:"))
    assert written.planner == {"dt": 0.1}


def test_a_plan_step_written_as_a_rounded_cycle_is_the_cycle():
    thirty = MINIMAL.replace("arena: {size: [4, 4]}", "arena: {size: [4, 4]}\nclock: {planner_hz: 30}")
    assert load_mission_text(thirty.replace("phases:", "planner: {dt: 0.0333333}\nphases:")).planner["dt"] == 0.0333333
    with pytest.raises(MissionError) as refused:
        load_mission_text(thirty.replace("phases:", "planner: {dt: 0.05}\nphases:"))
    assert "expected 0.0333333 s" in str(refused.value)
