# a scale meant as 0.5 typed as 0.005: a 1 cm square cannot hold four drones 0.4 m apart
# field: phases[0].pattern
# message: cannot hold 4 drones of group 'default' 0.4 m apart
name: bad
arena: {size: [4.0, 4.0], ceiling: 2.5}
robots:
  cf1: {uri: radio://0/80/2M/E7E7E7E701, initial_position: [0.0, 0.0, 0.0]}
  cf2: {uri: radio://0/80/2M/E7E7E7E702, initial_position: [1.0, 0.0, 0.0]}
  cf3: {uri: radio://0/80/2M/E7E7E7E703, initial_position: [-1.0, 0.0, 0.0]}
  cf4: {uri: radio://0/80/2M/E7E7E7E704, initial_position: [0.0, 1.0, 0.0]}
phases:
  - {name: one, pattern: {name: square, scale: 0.005}}
