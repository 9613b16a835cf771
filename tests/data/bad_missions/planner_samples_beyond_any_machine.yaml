# K 2e9 passed validation, then every worker asked torch for terabytes
# field: planner.samples
# message: expected a whole number from 1 to 65536
name: bad
arena: {size: [4.0, 4.0], ceiling: 2.5}
robots:
  cf1: {uri: radio://0/80/2M/E7E7E7E701, initial_position: [0.0, 0.0, 0.0]}
  cf2: {uri: radio://0/80/2M/E7E7E7E702, initial_position: [1.0, 0.0, 0.0]}
planner: {samples: 2000000000}
phases:
  - {name: one, pattern: circle}
