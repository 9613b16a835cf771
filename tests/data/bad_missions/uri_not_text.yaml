# a number where the URI belongs
# field: robots.cf1.uri
# message: expected a text, found 80
name: bad
arena: {size: [4.0, 4.0], ceiling: 2.5}
robots:
  cf1: {uri: 80, initial_position: [0.0, 0.0, 0.0]}
  cf2: {uri: radio://0/80/2M/E7E7E7E702, initial_position: [1.0, 0.0, 0.0]}
phases:
  - {name: one, pattern: circle}
