# full-width digits in a URI (str.isdigit and \d take them)
# field: robots.cf1.uri
# message: expected a Crazyflie radio URI
name: bad
arena: {size: [4.0, 4.0], ceiling: 2.5}
robots:
  cf1: {uri: radio://0/８０/2M/E7E7E7E701, initial_position: [0.0, 0.0, 0.0]}
phases:
  - {name: one, pattern: circle}
