"""The order in which lockstep workers plan a tick, and which neighbour plans each one plans on.

Workers plan a lockstep tick k in STAGES stages. A worker's stage at tick k is drawn from its name and k
(`stage`), so it changes from tick to tick but is the same in every run. A worker plans tick k on:

- the tick-k plans of the neighbours planned by workers of an earlier stage (it waits for them);
- the tick-(k-1) plans of the others, even when a faster worker's plan of tick k is already in.

Before this order, each worker planned on whatever plans had reached it, which depended on the other workers'
speed: two runs of a lockstep mission differed. Planning every drone on its neighbours' plans of tick k-1
alone (all workers in one stage) made runs repeatable but had more contacts: in the crossing mission two drones
flew side by side at 0.41 m, each planning to within 0.4 m of the other's plan of the tick before, until they
touched (docs/runtime.md, "Clock modes"). With two stages about half the pairs of neighbours plan one after the
other at each tick, as the race gave some of them, and a stage adds one hop on the bus to a tick's wall time,
not a planner call: the workers of one stage still plan side by side.
"""

from __future__ import annotations

import zlib
from collections.abc import Collection, Mapping

from groundstation.bus.payloads import Plan

STAGES = 2


def stage(worker: str, tick: int) -> int:
    """The stage (0 .. STAGES-1) in which `worker` plans lockstep tick `tick`."""
    return zlib.crc32(f"{worker}/{tick}".encode()) % STAGES


def usable_tick(plan: Plan, tick: int, my_stage: int) -> int:
    """The newest tick of the drone of `plan` that a worker of stage `my_stage` may plan tick `tick` on."""
    return tick if stage(plan.worker, tick) < my_stage else tick - 1


def plans_for_tick(newest: Mapping[str, Plan], earlier: Mapping[str, Plan], tick: int | None,
                   worker: str) -> dict[str, Plan]:
    """drone -> the plan a cycle of `worker` plans on: in wall-clock mode (tick None) the newest; in lockstep tick k
    the newest of a tick up to usable_tick (`earlier`: each drone's plan before its newest). Drones with neither
    are left out. A plan of tick k counts only after the drone's plan of tick k-1: on its first tick a drone is
    not waited for (`awaited`), so whether its plan came in first would differ from run to run."""
    if tick is None:
        return dict(newest)
    my_stage = stage(worker, tick)
    out = {}
    for drone, plan in newest.items():
        before = earlier.get(drone)
        chosen = next((p for p in (plan, before) if p is not None and p.tick is not None
                       and p.tick <= usable_tick(p, tick, my_stage)
                       and (p.tick < tick or (before is not None and before.tick == tick - 1))), None)
        if chosen is not None:
            out[drone] = chosen
    return out


def awaited(newest: Mapping[str, Plan], flying: Collection[str], tick: int, worker: str) -> list[str]:
    """The drones (of `flying`: in the swarm, planned elsewhere) whose plan a cycle of `worker` for tick k must wait
    for: each one that planned tick k-2 or later (so it plans every tick) and whose plan of usable_tick is not in
    yet."""
    my_stage = stage(worker, tick)
    return [d for d, plan in newest.items() if d in flying and plan.tick is not None
            and tick - 2 <= plan.tick < usable_tick(plan, tick, my_stage)]
