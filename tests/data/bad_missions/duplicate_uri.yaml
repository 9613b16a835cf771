# two drones on the same channel and address
# field: robots.cf3.uri
# message: same channel, datarate and address as cf1
name: bad
arena: {size: [4.0, 4.0], ceiling: 2.5}
robots:
  cf1: {uri: radio://0/80/2M/E7E7E7E701, initial_position: [0.0, 0.0, 0.0]}
  cf2: {uri: radio://0/80/2M/E7E7E7E702, initial_position: [1.0, 0.0, 0.0]}
  cf3: {uri: radio://0/80/2M/e7e7e7e701, initial_position: [-1.0, 0.0, 0.0]}
phases:
  - {name: one, pattern: circle}
