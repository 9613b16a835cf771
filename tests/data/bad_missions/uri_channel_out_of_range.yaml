# a channel beyond the Crazyradio's 0..125 (checked by the drivers' URI parser)
# field: robots.cf2.uri
# message: channel must be an integer 0-125
name: bad
arena: {size: [4.0, 4.0], ceiling: 2.5}
robots:
  cf1: {uri: radio://0/80/2M/E7E7E7E701, initial_position: [0.0, 0.0, 0.0]}
  cf2: {uri: radio://0/200/2M/E7E7E7E702, initial_position: [1.0, 0.0, 0.0]}
phases:
  - {name: one, pattern: circle}
