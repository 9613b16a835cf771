# the same drone killed by two events
# field: events[1].kill[0]
# message: already killed by events[0]
name: bad
arena: {size: [4.0, 4.0], ceiling: 2.5}
robots:
  cf1: {uri: radio://0/80/2M/E7E7E7E701, initial_position: [0.0, 0.0, 0.0]}
  cf2: {uri: radio://0/80/2M/E7E7E7E702, initial_position: [1.0, 0.0, 0.0]}
phases:
  - {name: one, pattern: circle}
events:
  - {at_s: 5.0, kill: [cf1]}
  - {at_s: 6.0, kill: [cf1]}
