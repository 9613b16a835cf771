# a moving pattern whose path leaves the arena
# field: phases[0].path[1]
# message: outside the arena
name: bad
arena: {size: [4.0, 4.0], ceiling: 2.5}
robots:
  cf1: {uri: radio://0/80/2M/E7E7E7E701, initial_position: [0.0, 0.0, 0.0]}
  cf2: {uri: radio://0/80/2M/E7E7E7E702, initial_position: [1.0, 0.0, 0.0]}
phases:
  - {name: one, pattern: circle, path: [[0, 0], [1.8, 0]], speed: 0.3}
