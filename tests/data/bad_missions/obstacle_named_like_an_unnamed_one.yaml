# an unnamed obstacle's body is static<i> / dynamic<i>: a named one may not take that name
# field: obstacles.static[1].name
# message: 'static0' is already the name of obstacles.static[0]
name: bad
arena: {size: [4.0, 4.0], ceiling: 2.5}
robots:
  cf1: {uri: radio://0/80/2M/E7E7E7E701, initial_position: [0.0, 0.0, 0.0]}
  cf2: {uri: radio://0/80/2M/E7E7E7E702, initial_position: [1.0, 0.0, 0.0]}
obstacles:
  static:
    - {centre: [-1.5, 1.5], radius: 0.2}
    - {name: static0, centre: [1.5, 1.5], radius: 0.2}
phases:
  - {name: one, pattern: circle}
