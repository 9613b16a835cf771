# a radius whose square overflowed the packing check (a traceback)
# field: robot_types.big.radius
# message: expected a number within +-1e+09
name: bad
arena: {size: [4.0, 4.0], ceiling: 2.5}
robot_types: {big: {radius: 1.0e+200}}
robots:
  cf1: {uri: radio://0/80/2M/E7E7E7E701, initial_position: [0.0, 0.0, 0.0], type: big}
phases:
  - {name: one, pattern: circle}
