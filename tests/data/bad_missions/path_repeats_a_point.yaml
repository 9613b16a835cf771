# a moving pattern's path that stands still between two points (the batch simulator refused it later)
# field: phases[0].path[1]
# message: repeats point 0
name: bad
arena: {size: [4.0, 4.0], ceiling: 2.5}
robots:
  cf1: {uri: radio://0/80/2M/E7E7E7E701, initial_position: [0.0, 0.0, 0.0]}
  cf2: {uri: radio://0/80/2M/E7E7E7E702, initial_position: [1.0, 0.0, 0.0]}
phases:
  - {name: one, pattern: {name: circle, size: 1.0}, path: [[0.0, 0.0], [0.0, 0.0], [0.5, 0.0]], speed: 0.5,
     trigger: {type: waypoint}}
