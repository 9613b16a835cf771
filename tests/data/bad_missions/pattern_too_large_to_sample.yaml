# a pattern of 1e8 m^2: its lattice was to take terabytes (an allocation error: a traceback)
# field: phases[0].pattern.area
# message: too large to sample
name: bad
arena: {size: [4.0, 4.0], ceiling: 2.5}
robots:
  cf1: {uri: radio://0/80/2M/E7E7E7E701, initial_position: [0.0, 0.0, 0.0]}
  cf2: {uri: radio://0/80/2M/E7E7E7E702, initial_position: [1.0, 0.0, 0.0]}
phases:
  - {name: one, pattern: {name: circle, area: 1.0e+8}}
