# a moving obstacle that sweeps over a drone waiting for the takeoff
# field: robots.cf2.initial_position
# message: from the path of dynamic obstacle 0
name: bad
arena: {size: [4.0, 4.0], ceiling: 2.5}
robots:
  cf1: {uri: radio://0/80/2M/E7E7E7E701, initial_position: [0.0, 1.5, 0.0]}
  cf2: {uri: radio://0/80/2M/E7E7E7E702, initial_position: [1.0, 0.0, 0.0]}
obstacles:
  dynamic:
    - {centre: [0.0, 0.0], radius: 0.2, amplitude: 1.5, direction: [1.0, 0.0], speed: 0.5}
phases:
  - {name: one, pattern: circle}
