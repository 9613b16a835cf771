"""The lockstep planning order: which neighbour plans a worker plans a tick on, and which it waits for."""

from __future__ import annotations

import numpy as np

from groundstation.bus.payloads import Plan
from groundstation.runtime.stages import STAGES, awaited, plans_for_tick, stage

TICK = 40


def _plan(drone: str, worker: str, tick: int | None) -> Plan:
    return Plan(drone=drone, group="default", worker=worker, cycle=0, tick=tick, stamp_s=0.1 * (tick or 0),
                dt_s=0.1, trajectory=np.zeros((16, 3)), covariance=np.zeros((16, 3, 3)), planner_hz=10.0)


def _workers_by_stage(tick: int) -> dict[int, list[str]]:
    out: dict[int, list[str]] = {}
    for i in range(1, 40):
        out.setdefault(stage(f"w{i}", tick), []).append(f"w{i}")
    return out


def test_a_workers_stage_is_fixed_by_its_name_and_the_tick_and_changes_from_tick_to_tick():
    assert STAGES == 2
    assert [stage("w3", k) for k in range(50)] == [stage("w3", k) for k in range(50)]
    assert len({stage("w3", k) for k in range(50)}) == STAGES
    # about half the workers plan in each stage
    for k in range(20):
        by_stage = _workers_by_stage(k)
        assert all(10 <= len(by_stage.get(s, [])) <= 29 for s in range(STAGES))


def test_a_later_stage_plans_on_the_earlier_stages_plans_of_the_tick_and_on_the_others_of_the_tick_before():
    by_stage = _workers_by_stage(TICK)
    early, late, late2 = by_stage[0][0], by_stage[1][0], by_stage[1][1]
    newest = {"cf1": _plan("cf1", early, TICK), "cf2": _plan("cf2", late2, TICK),
              "cf3": _plan("cf3", late2, TICK - 1), "cf4": _plan("cf4", early, None),
              "cf5": _plan("cf5", early, TICK), "cf6": _plan("cf6", early, TICK)}
    earlier = {"cf1": _plan("cf1", early, TICK - 1), "cf2": _plan("cf2", late2, TICK - 1),
               "cf3": _plan("cf3", late2, TICK - 2), "cf6": _plan("cf6", early, TICK - 5)}
    # stage 1 (`late`): cf1's plan of this tick (stage 0 came first), cf2's of the tick before though its plan of
    # this tick is in (the same stage), cf3's of the tick before; a wall-clock plan (tick None) is never mixed in;
    # nothing of this tick from drones that did not plan the tick before (cf5's first plan, cf6 back after a gap):
    # they are not waited for, so their plan may or may not have come in
    chosen = plans_for_tick(newest, earlier, TICK, late)
    assert {d: p.tick for d, p in chosen.items()} == {"cf1": TICK, "cf2": TICK - 1, "cf3": TICK - 1, "cf6": TICK - 5}
    # stage 0 plans on the tick before for every neighbour
    chosen = plans_for_tick(newest, earlier, TICK, early)
    assert {d: p.tick for d, p in chosen.items()} == {"cf1": TICK - 1, "cf2": TICK - 1, "cf3": TICK - 1,
                                                       "cf6": TICK - 5}
    assert plans_for_tick(newest, earlier, None, late) == newest  # wall clock: the newest of each


def test_a_cycle_waits_for_the_plans_it_plans_on_from_drones_that_plan_every_tick():
    by_stage = _workers_by_stage(TICK)
    early, late = by_stage[0][0], by_stage[1][0]
    newest = {
        "cf1": _plan("cf1", early, TICK - 1),   # stage 0 planned tick k-1, not k yet
        "cf2": _plan("cf2", early, TICK),       # stage 0, tick k in
        "cf3": _plan("cf3", late, TICK - 2),    # stage 1, tick k-1 not in yet
        "cf4": _plan("cf4", late, TICK - 1),    # stage 1, tick k-1 in
        "cf5": _plan("cf5", early, TICK - 3),   # stopped planning (landed, its worker gone)
        "cf6": _plan("cf6", early, TICK - 1),   # not in the swarm any more
    }
    flying = {"cf1", "cf2", "cf3", "cf4", "cf5"}
    assert awaited(newest, flying, TICK, late) == ["cf1", "cf3"]
    assert awaited(newest, flying, TICK, early) == ["cf3"]
