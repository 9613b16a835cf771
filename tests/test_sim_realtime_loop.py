"""The wall-clock loop: sim time follows wall time, and with a wake period it wakes once per period."""

from __future__ import annotations

import pytest

from sim_backend.crazyflie import VirtualCrazyflie
from sim_backend.realtime import RealTimeLoop
from sim_backend.world import World, WorldConfig


def _world() -> World:
    world = World(WorldConfig(physics_hz=480.0))
    world.add_crazyflie(VirtualCrazyflie("cf1", (0.0, 0.0, 0.0), uri="radio://0/80/2M/E7E7E7E701"))
    return world


def test_with_a_wake_period_the_loop_wakes_once_per_period_and_each_wake_ends_on_a_period():
    world = _world()
    ends = []
    loop = RealTimeLoop(world, on_step=lambda w: ends.append(w.step_count), wake_period_s=4 / 480.0)
    with loop:
        assert loop.wait_until(lambda w: w.step_count >= 120, timeout=10.0)  # 0.25 s of sim time
        wakes, steps = loop.wakes, world.step_count
    # a wake that runs late runs more steps, never more wakes: at most one per 4 steps (+ the first)
    assert wakes <= steps // 4 + 2
    assert ends == list(range(1, len(ends) + 1))  # every physics step ran, in order


def test_a_wake_period_below_the_physics_step_is_refused():
    with pytest.raises(ValueError, match="at least the physics step"):
        RealTimeLoop(_world(), wake_period_s=0.001)
