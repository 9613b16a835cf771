"""A mission's room as a sim_backend World: one VirtualCrazyflie per enabled robot, the mission's obstacles.

Drones start at their `initial_position` (a z above the floor is a platform) with
their radio URI (the mock radio addresses them by it), their robot type's
radius and battery thresholds, and the arena's floor. Obstacles keep the
catalog's names (groundstation.tracking.catalog), which is how motion capture
and the tracker name them; a dynamic obstacle with amplitude 0 stands still.
"""

from __future__ import annotations

import logging

from drivers.mock_radio import MockRadioConfig
from groundstation.mission import Mission
from groundstation.tracking.catalog import RoomCatalog
from sim_backend.crazyflie import CrazyflieConfig, VirtualCrazyflie
from sim_backend.mocap import MocapConfig
from sim_backend.obstacles import SinusoidalObstacle, StaticObstacle
from sim_backend.world import World, WorldConfig

log = logging.getLogger("gs.sim")


def tick_steps(mission: Mission) -> int:
    """Physics steps per planner tick: round(physics_hz / planner_hz), at least 1 (a tick is a whole number of steps)."""
    ratio = mission.clock.physics_hz / mission.clock.planner_hz
    steps = max(1, round(ratio))
    if abs(ratio - steps) > 1e-9:
        log.warning("physics_hz / planner_hz = %.4f is not a whole number: a tick is %d physics steps (%.4f s)",
                    ratio, steps, steps / mission.clock.physics_hz)
    return steps


def build_world(mission: Mission, catalog: RoomCatalog | None = None, *, mock_radio: bool = True) -> World:
    """The World of `mission`; with `mock_radio` it owns the mocked air the radio manager's packets are injected into."""
    catalog = catalog or RoomCatalog.from_mission(mission)
    world = World(WorldConfig(physics_hz=mission.clock.physics_hz, obstacle_marker_z=mission.takeoff.height),
                  radio=MockRadioConfig() if mock_radio else None)
    for robot in mission.drones:
        battery = mission.robot_type(robot).battery
        config = CrazyflieConfig(floor_z=mission.arena.floor, battery_warning_v=battery.voltage_warning,
                                 battery_critical_v=battery.voltage_critical)
        cf = VirtualCrazyflie(robot.name, tuple(robot.initial_position), uri=robot.uri, config=config)
        world.add_crazyflie(cf, radius=mission.robot_type(robot).radius)
    for info in catalog.obstacles:
        ob = info.source
        if info.moving:
            world.add_obstacle(SinusoidalObstacle(info.name, tuple(ob.centre), ob.radius, tuple(ob.direction),
                                                  ob.amplitude, ob.angular_frequency, ob.phase))
        else:
            world.add_obstacle(StaticObstacle(info.name, tuple(ob.centre), ob.radius))
    return world


def mocap_config(mission: Mission, seed: int = 0) -> MocapConfig:
    """The emitter's settings from drivers.mocap: rate, position noise, dropout; `seed` seeds noise and dropouts."""
    m = mission.drivers.mocap
    return MocapConfig(rate_hz=m.rate_hz, position_noise_std=m.noise_std_m, dropout_probability=m.dropout, seed=seed)
