# an event before the mission starts
# field: events[0].at_s
# message: expected a number >= 0, found -1.0
name: bad
arena: {size: [4.0, 4.0], ceiling: 2.5}
robots:
  cf1: {uri: radio://0/80/2M/E7E7E7E701, initial_position: [0.0, 0.0, 0.0]}
  cf2: {uri: radio://0/80/2M/E7E7E7E702, initial_position: [1.0, 0.0, 0.0]}
phases:
  - {name: one, pattern: circle}
events:
  - {at_s: -1.0, kill: [cf1]}
