# a dongle index the radios section would refuse, written in a URI
# field: robots.cf1.uri
# message: dongle must be a number 0-15
name: bad
arena: {size: [4.0, 4.0], ceiling: 2.5}
robots:
  cf1: {uri: radio://16/80/2M/E7E7E7E701, initial_position: [0.0, 0.0, 0.0]}
phases:
  - {name: one, pattern: circle}
