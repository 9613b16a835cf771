# motion capture sees one rigid body per name: an obstacle called cf1 passed gs validate, then the sim and the
# tracker refused it at their start
# field: obstacles.static[0].name
# message: 'cf1' is already the name of robots.cf1
name: bad
arena: {size: [4.0, 4.0], ceiling: 2.5}
robots:
  cf1: {uri: radio://0/80/2M/E7E7E7E701, initial_position: [0.0, 0.0, 0.0]}
  cf2: {uri: radio://0/80/2M/E7E7E7E702, initial_position: [1.0, 0.0, 0.0]}
obstacles:
  static:
    - {name: cf1, centre: [-1.5, 1.5], radius: 0.2}
phases:
  - {name: one, pattern: circle}
