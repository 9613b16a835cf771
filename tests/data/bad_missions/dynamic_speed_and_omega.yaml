# a dynamic obstacle with both speed and omega
# field: obstacles.dynamic[0]
# message: exactly one of speed
name: bad
arena: {size: [4.0, 4.0], ceiling: 2.5}
robots:
  cf1: {uri: radio://0/80/2M/E7E7E7E701, initial_position: [0.0, 0.0, 0.0]}
  cf2: {uri: radio://0/80/2M/E7E7E7E702, initial_position: [1.0, 0.0, 0.0]}
phases:
  - {name: one, pattern: circle}
obstacles:
  dynamic:
    - {centre: [0.0, 1.5], radius: 0.2, amplitude: 1.0, speed: 0.8, omega: 0.8}
