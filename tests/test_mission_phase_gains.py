"""A phase's `planner` gains: the batch simulator plans that phase, and only that phase, with them."""

import torch

from groundstation.experiments.mission_sim import fly_mission, phase_gains
from groundstation.mission import load_mission_text

MISSION = """
name: two_phases
arena: {size: [8.0, 8.0]}
robots:
  cf1: {uri: radio://0/80/2M/E7E7E7E701, initial_position: [-1.5, -0.5, 0.0]}
  cf2: {uri: radio://0/80/2M/E7E7E7E702, initial_position: [-1.5, 0.5, 0.0]}
  cf3: {uri: radio://0/80/2M/E7E7E7E703, initial_position: [1.5, -0.5, 0.0]}
  cf4: {uri: radio://0/80/2M/E7E7E7E704, initial_position: [1.5, 0.5, 0.0]}
planner:
  samples: 32
  horizon: 6
  energies: [boundary, attraction, control_effort]
  collision: none
phases:
  - {name: gather, pattern: circle, trigger: {type: timeout, after_s: 1.0}}
  - name: hold
    pattern: square
    centre: [2.5, 0.0]
    trigger: {type: timeout, after_s: 1.0}
"""
# a control effort so dear that the drones hardly set off towards the square, 2.5 m away
STILL = MISSION + "    planner: {control_effort: {weight: 500.0}}\n"


def test_a_phase_plans_with_its_own_gains_and_the_phases_before_it_do_not_see_them():
    plain = fly_mission(load_mission_text(MISSION), trials=2, seed=3)
    still_mission = load_mission_text(STILL)
    still = fly_mission(still_mission, trials=2, seed=3)
    first, second = plain.schedule.spans
    assert (first.first, first.last) == (0, 10) and second.first == 11
    gather, hold = slice(0, first.last + 1), slice(second.first, second.last + 1)
    # the same seeds: identical until the second phase starts, then far less control in it
    torch.testing.assert_close(still.result.controls[gather], plain.result.controls[gather], rtol=0, atol=0)
    effort = {name: run.result.controls[hold].norm(dim=-1).mean().item()
              for name, run in (("plain", plain), ("still", still))}
    assert effort["still"] < 0.5 * effort["plain"], effort
    assert phase_gains(still_mission) == {"hold": {"control_effort": {"weight": 500.0}}}
    assert phase_gains(load_mission_text(MISSION)) == {}
