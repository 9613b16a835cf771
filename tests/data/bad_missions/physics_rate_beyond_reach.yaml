# 1e9 physics steps a second validated, and one 0.1 s tick then took the sim about 20 minutes
# field: clock.physics_hz
# message: expected a number <= 10000
name: bad
arena: {size: [4.0, 4.0], ceiling: 2.5}
clock: {planner_hz: 10, physics_hz: 1.0e+9}
robots:
  cf1: {uri: radio://0/80/2M/E7E7E7E701, initial_position: [0.0, 0.0, 0.0]}
  cf2: {uri: radio://0/80/2M/E7E7E7E702, initial_position: [1.0, 0.0, 0.0]}
phases:
  - {name: one, pattern: circle}
