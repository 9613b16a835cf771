"""The patterns the sequencer publishes and the figures it measures (groundstation.runtime.formation)."""

from __future__ import annotations

import math

import numpy as np
import pytest
import torch

from groundstation.bus.payloads import PatternUpdate
from groundstation.mission import load_mission
from groundstation.patterns import build_pattern, pattern_area
from groundstation.patterns.lattice import _inside_points
from groundstation.runtime.formation import (centre_at, check_update, formation_figures, group_figures, group_pattern,
                                             hold_update, path_end_s, pattern_update, region_at, sized_description)

HEALING = load_mission("mission_files/self_healing.yaml")  # 15 drones in A (aero.yaml takes long to validate)
CROSSING = load_mission("mission_files/crossing.yaml")
GATE = load_mission("mission_files/gate.yaml")


def test_an_unsized_description_gets_the_area_of_its_agents_and_a_sized_one_is_kept():
    assert sized_description("A", 15, 0.3) == {"name": "A", "area": pytest.approx(4.5)}
    given = {"name": "triangle", "size": 3.5, "rotation": -90}
    assert sized_description(given, 4, 0.6) == given


def test_the_published_pattern_is_the_validated_one_and_shrinks_with_the_swarm():
    full = group_pattern(HEALING, 0, "default", 15, start_s=3.0)
    assert full.scale == 1.0 and full.reference_agents == 15 and full.agents == 15
    reference = build_pattern("A", agents=15, area_per_agent=HEALING.area_per_agent)
    assert pattern_area(region_at(full, 3.0)) == pytest.approx(pattern_area(reference), rel=0.01)
    # elastic sizing s = sqrt(N / N_ref): 11 drones keep the density of 15
    shrunk = group_pattern(HEALING, 0, "default", 11, start_s=3.0)
    assert shrunk.scale == pytest.approx(math.sqrt(11 / 15))
    assert pattern_area(region_at(shrunk, 3.0)) == pytest.approx(HEALING.area_per_agent * 11, rel=0.03)


def test_each_group_has_its_own_placement_and_the_update_survives_the_bus():
    update = pattern_update(CROSSING, 0, {"red": 6, "blue": 6}, start_s=0.0, stamp_s=0.0)
    again = PatternUpdate.decode(update.encode())
    red, blue = region_at(again.groups["red"], 0.0), region_at(again.groups["blue"], 0.0)
    assert red.sdf(torch.tensor([-1.5, -1.5])) < 0 < red.sdf(torch.tensor([1.5, 1.5]))
    assert blue.sdf(torch.tensor([1.5, 1.5])) < 0 < blue.sdf(torch.tensor([-1.5, -1.5]))
    assert again.groups["red"].height is None


def test_a_moving_pattern_follows_its_path_at_its_speed_and_then_stays_at_the_end():
    moving = group_pattern(GATE, 1, "default", 4, start_s=10.0)
    assert centre_at(moving, 5.0) == pytest.approx((-4.5, 0.0))
    assert centre_at(moving, 20.0) == pytest.approx((-4.5 + 3.0, 0.0))  # 10 s at 0.3 m/s
    assert path_end_s(moving) == pytest.approx(10.0 + 9.0 / 0.3)
    assert centre_at(moving, 100.0) == pytest.approx((4.5, 0.0))
    assert path_end_s(group_pattern(GATE, 0, "default", 4, 0.0)) is None


def test_figures_of_a_formation_against_its_region():
    region = region_at(group_pattern(HEALING, 0, "default", 15, 0.0), 0.0)
    xmin, ymin, xmax, ymax = region.bounds
    g = torch.Generator().manual_seed(0)
    cand = torch.rand(1500, 2, generator=g, dtype=torch.float64) * torch.tensor([xmax - xmin, ymax - ymin]) \
        + torch.tensor([xmin, ymin])
    inside = cand[region.sdf(cand) < 0]
    # farthest-point spread of 15 points inside: covers most of the A
    chosen = [0]
    for _ in range(14):
        d = torch.cdist(inside, inside[chosen]).min(dim=1).values
        chosen.append(int(d.argmax()))
    spread = formation_figures(np.c_[inside[chosen].numpy(), np.ones(15)], region)
    huddled = formation_figures(np.tile([[xmin - 1.0, ymin - 1.0, 1.0]], (15, 1)) + np.arange(15)[:, None] * 0.01, region)
    assert spread.coverage > 0.85 and spread.pattern_score == 1.0 and spread.agents == 15
    assert huddled.coverage == 0.0 and huddled.pattern_score == 0.0
    empty = formation_figures(np.zeros((0, 3)), region)
    assert empty.agents == 0 and empty.uniformity is None


def test_a_formation_carried_along_a_moving_pattern_measures_the_same_and_builds_one_lattice():
    moving = group_pattern(GATE, 1, "default", 4, start_s=10.0)
    offsets = np.array([[0.0, 0.6], [-0.5, -0.3], [0.5, -0.3], [0.0, 0.0]])
    static = region_at(moving, 10.0)
    expected = formation_figures(offsets + centre_at(moving, 10.0), static)
    _inside_points.cache_clear()
    for t in (10.0, 13.7, 21.1, 29.9):
        got = group_figures(np.c_[offsets + centre_at(moving, t), np.ones(4)], moving, t)
        assert got == pytest.approx(expected)
    assert _inside_points.cache_info().currsize == 1  # one metric lattice for the whole path
    assert group_figures(np.zeros((0, 3)), moving, 12.0).agents == 0  # nobody in the swarm: figures of none


def test_the_hold_pattern_is_a_disc_around_each_drone_at_the_landing_height():
    positions = {"red": {"cf1": [0.0, 0.0, 1.0], "cf2": [1.0, 0.5, 1.0]}, "blue": {}}
    update = hold_update(positions, phase_index=1, stamp_s=7.0, height=0.05)
    assert set(update.groups) == {"red"} and update.phase_name == "hold"
    red = update.groups["red"]
    assert red.height == 0.05 and red.agents == 2
    region = region_at(PatternUpdate.decode(update.encode()).groups["red"], 7.0)
    phi = region.sdf(torch.tensor([[0.0, 0.0], [1.0, 0.5], [0.5, 0.25]], dtype=torch.float64))
    assert phi[0] < 0 and phi[1] < 0 and phi[2] > 0


@pytest.mark.parametrize("path", ["mission_files/aero.yaml", "mission_files/sysu.yaml", "mission_files/crossing.yaml",
                                  "mission_files/gate.yaml", "mission_files/self_healing.yaml"])
def test_every_shipped_phase_passes_the_check_a_worker_makes_of_a_pattern(path):
    mission = load_mission(path)
    for index in range(len(mission.phases)):
        agents = {g: len(mission.group_members(g)) for g in mission.group_names}
        check_update(pattern_update(mission, index, agents, start_s=0.0, stamp_s=0.0), mission.arena.box)


@pytest.mark.parametrize(("change", "words"), [
    ({"desc": {}}, "expected exactly one of name, polygon"),  # the worker's planning cycle raised it
    ({"desc": {"name": "circle", "size": 1e6}}, "too large to sample"),  # a grid no memory holds
    ({"desc": {"name": "circle", "size": 100.0}}, "far outside the arena"),
    ({"centre": np.array([1e6, 0.0])}, "far outside the arena"),
    ({"desc": {"name": "circle", "size": 1e-300}}, "under 0.01 m"),  # its density was not finite: NaN setpoints
])
def test_a_pattern_a_worker_could_not_plan_on_is_refused_naming_the_group(change, words):
    import dataclasses

    from groundstation.bus.payloads import PayloadError

    mission = load_mission("mission_files/demo.yaml")
    update = pattern_update(mission, 0, {"default": 4}, start_s=0.0, stamp_s=0.0)
    bad = dataclasses.replace(update, groups={"default": dataclasses.replace(update.groups["default"], **change)})
    with pytest.raises(PayloadError, match=rf"PatternUpdate\.groups\.default: .*{words}"):
        check_update(bad, mission.arena.box)
