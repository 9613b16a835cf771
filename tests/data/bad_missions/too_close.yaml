# initial positions 0.3 m apart (collision distance 0.4 m)
# field: robots.cf2.initial_position
# message: 0.30 m from cf1, closer than their collision distance 0.40 m
name: bad
arena: {size: [4.0, 4.0], ceiling: 2.5}
robots:
  cf1: {uri: radio://0/80/2M/E7E7E7E701, initial_position: [0.0, 0.0, 0.0]}
  cf2: {uri: radio://0/80/2M/E7E7E7E702, initial_position: [0.3, 0.0, 0.0]}
phases:
  - {name: one, pattern: circle}
