# a text where a number belongs
# field: arena.ceiling
# message: expected a number, found the text 'high'
name: bad
arena: {size: [4.0, 4.0], ceiling: high}
robots:
  cf1: {uri: radio://0/80/2M/E7E7E7E701, initial_position: [0.0, 0.0, 0.0]}
  cf2: {uri: radio://0/80/2M/E7E7E7E702, initial_position: [1.0, 0.0, 0.0]}
phases:
  - {name: one, pattern: circle}
