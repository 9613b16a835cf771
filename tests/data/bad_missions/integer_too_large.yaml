# an integer no float holds (float() of it overflowed: a traceback)
# field: area_per_agent
# message: expected a number within
name: bad
arena: {size: [4.0, 4.0], ceiling: 2.5}
area_per_agent: 1111111111111111111111111111111111111111
robots:
  cf1: {uri: radio://0/80/2M/E7E7E7E701, initial_position: [0.0, 0.0, 0.0]}
  cf2: {uri: radio://0/80/2M/E7E7E7E702, initial_position: [1.0, 0.0, 0.0]}
phases:
  - {name: one, pattern: circle}
