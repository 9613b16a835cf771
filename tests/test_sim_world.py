"""The world: fixed physics rate, static and sinusoidal obstacles, crash detection and what a crash does."""

from __future__ import annotations

import math
import random

import pytest

from drivers.crtp import GoTo, Takeoff
from drivers.mock_radio import MockRadioConfig, MockRadioDriver
from groundstation.errors import InputError
from sim_backend.crazyflie import VirtualCrazyflie
from sim_backend.obstacles import SinusoidalObstacle, StaticObstacle
from sim_backend.world import World, WorldConfig


def _world(positions, physics_hz=240.0):
    world = World(WorldConfig(physics_hz=physics_hz), radio=MockRadioConfig())
    cfs = [
        world.add_crazyflie(VirtualCrazyflie(f"cf{i + 1}", p, uri=f"radio://0/80/2M/E7E7E7E70{i + 1}"))
        for i, p in enumerate(positions)
    ]
    driver = MockRadioDriver(world.radio)
    return world, cfs, [driver.connect(cf.radio.__str__()) for cf in cfs]


@pytest.mark.parametrize("hz", [100.0, 240.0, 500.0])
def test_physics_rate_is_configurable_and_time_does_not_drift(hz):
    world, (cf,), (link,) = _world([(0.0, 0.0, 0.0)], physics_hz=hz)
    link.send(Takeoff(1.0, 1.0).encode())
    world.run_for(2.0)
    assert world.step_count == round(2.0 * hz) and world.time == 2.0
    assert world.dt == pytest.approx(1.0 / hz)
    assert cf.position[2] == pytest.approx(1.0, abs=0.02)


def test_sinusoidal_obstacle_moves_as_in_the_paper():
    o = SinusoidalObstacle.with_peak_speed("o1", (1.0, 2.0), 0.3, (3.0, 4.0), amplitude=2.0, peak_speed=0.8, phase=0.5)
    assert o.direction == pytest.approx((0.6, 0.8)) and o.omega == pytest.approx(0.4) and o.peak_speed == pytest.approx(0.8)
    for t in (0.0, 1.3, 7.7):
        s = 2.0 * math.sin(0.4 * t + 0.5)
        assert o.position(t) == pytest.approx((1.0 + 0.6 * s, 2.0 + 0.8 * s))
        assert math.hypot(*o.velocity(t)) <= 0.8 + 1e-12
    rng = random.Random(0)
    speeds = [SinusoidalObstacle.random(rng, f"o{i}", (0, 0), 0.3).peak_speed for i in range(50)]
    assert 0.7 <= min(speeds) and max(speeds) <= 1.0


def test_obstacle_and_world_inputs_are_checked():
    with pytest.raises(InputError, match="obstacles.o1.radius"):
        StaticObstacle("o1", (0.0, 0.0), -0.2)
    with pytest.raises(InputError, match="obstacles.o2.direction"):
        SinusoidalObstacle("o2", (0.0, 0.0), 0.2, (0.0, 0.0), 1.0, 1.0)
    with pytest.raises(InputError, match="obstacles.o3.centre"):
        StaticObstacle("o3", (0.0,), 0.2)
    with pytest.raises(InputError, match="world.physics_hz"):
        WorldConfig(physics_hz=0)
    world, _, _ = _world([(0.0, 0.0, 0.0)])
    with pytest.raises(InputError, match="already exists"):
        world.add_obstacle(StaticObstacle("cf1", (5.0, 5.0), 0.2))


def test_drones_closer_than_two_radii_crash_once_and_fall():
    world, (a, b), (la, lb) = _world([(0.0, 0.0, 0.0), (2.0, 0.0, 0.0)])
    la.send(Takeoff(1.0, 1.0).encode())
    lb.send(Takeoff(1.0, 1.0).encode())
    world.run_for(1.5)
    assert world.crash_events == []
    la.send(GoTo(2.0, 0.0, 1.0, 0.0, 2.0).encode())
    events = world.run_for(2.0)
    assert len(events) == 1
    event = events[0]
    assert (event.kind, event.drone, event.other) == ("drone-drone", "cf1", "cf2")
    assert 0.35 < event.distance < 0.4  # 2 r_agent, detected within one step of motion
    assert a.crashed and b.crashed and not a.motors_on
    world.run_for(1.0)
    assert a.position[2] == 0.0 and b.position[2] == 0.0 and a.status == "crashed"
    la.send(Takeoff(1.0, 1.0).encode())
    world.run_for(1.0)
    assert a.position[2] == 0.0 and a.ignored["crashed"] == 1
    assert len(world.crash_events) == 1  # reported once


def test_drones_parked_close_together_have_not_crashed():
    world, cfs, _ = _world([(0.0, 0.0, 0.0), (0.3, 0.0, 0.0)])
    assert world.run_for(1.0) == []


def test_flying_into_a_static_obstacle_is_a_crash():
    world, (cf,), (link,) = _world([(0.0, 0.0, 0.0)])
    world.add_obstacle(StaticObstacle("pillar", (2.0, 0.0), 0.3))
    link.send(Takeoff(1.0, 1.0).encode())
    world.run_for(1.5)
    link.send(GoTo(3.0, 0.0, 1.0, 0.0, 3.0).encode())
    events = world.run_for(3.0)
    assert [(e.kind, e.drone, e.other) for e in events] == [("drone-obstacle", "cf1", "pillar")]
    assert 0.45 < events[0].distance < 0.5  # r_agent + r_obstacle
    assert cf.position[0] < 1.7  # stopped flying on, fell near the pillar's edge


def test_a_dynamic_obstacle_hits_a_hovering_drone_when_the_sine_says():
    world, (cf,), (link,) = _world([(0.0, 0.0, 0.0)])
    world.add_obstacle(SinusoidalObstacle("walker", (0.0, -2.0), 0.3, (0.0, 1.0), amplitude=2.0, omega=0.5))
    link.send(Takeoff(1.0, 1.0).encode())
    events = world.run_for(3.0)
    expected = 2 * math.asin(0.75)  # y(t) = -2 + 2 sin(0.5 t) reaches -0.5 = -(r_agent + r_obstacle)
    assert len(events) == 1 and events[0].other == "walker"
    assert events[0].time == pytest.approx(expected, abs=world.dt)


def test_rigid_bodies_are_the_drones_and_the_moving_obstacles():
    world, cfs, _ = _world([(0.0, 0.0, 0.0), (1.0, 0.0, 0.0)])
    world.add_obstacle(StaticObstacle("pillar", (5.0, 5.0), 0.3))
    world.add_obstacle(SinusoidalObstacle("walker", (5.0, -5.0), 0.3, (1.0, 0.0), 1.0, 1.0))
    world.run_for(0.5)
    bodies = {b.name: b for b in world.rigid_bodies()}
    assert set(bodies) == {"cf1", "cf2", "walker"}
    assert bodies["walker"].position == pytest.approx((5.0 + math.sin(0.5), -5.0, world.config.obstacle_marker_z))
    assert bodies["cf2"].quaternion == (0.0, 0.0, 0.0, 1.0)


def test_a_drone_can_have_its_own_collision_radius():
    world = World(radio=MockRadioConfig())
    small = [
        world.add_crazyflie(VirtualCrazyflie(f"s{i}", (0.3 * i, 0.0, 1.0), uri=f"radio://0/80/2M/E7E7E7E70{i}"), radius=0.1)
        for i in range(2)
    ]
    world.add_crazyflie(VirtualCrazyflie("big", (5.0, 0.0, 1.0), uri="radio://0/80/2M/E7E7E7E709"))
    world.add_crazyflie(VirtualCrazyflie("big2", (5.3, 0.0, 1.0), uri="radio://0/80/2M/E7E7E7E708"))
    events = world.step()  # all four start 1 m up and 0.3 m apart in pairs: only the 0.2 m pair collides
    assert [(e.drone, e.other) for e in events] == [("big", "big2")]
    assert not any(cf.crashed for cf in small)
    with pytest.raises(InputError, match="s9.radius"):
        world.add_crazyflie(VirtualCrazyflie("s9", (9.0, 9.0, 0.0), uri="radio://0/80/2M/E7E7E7E7A9"), radius=-1.0)
