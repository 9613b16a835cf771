# both arena size and bounds
# field: arena
# message: give exactly one of size
name: bad
arena: {size: [4.0, 4.0], bounds: [-2, -2, 2, 2]}
robots:
  cf1: {uri: radio://0/80/2M/E7E7E7E701, initial_position: [0.0, 0.0, 0.0]}
  cf2: {uri: radio://0/80/2M/E7E7E7E702, initial_position: [1.0, 0.0, 0.0]}
phases:
  - {name: one, pattern: circle}
