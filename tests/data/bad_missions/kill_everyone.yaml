# two events that together kill every enabled drone: nothing is left to form the pattern
# field: events
# message: the events kill all 3 enabled drones
name: bad
arena: {size: [4.0, 4.0], ceiling: 2.5}
robots:
  cf1: {uri: radio://0/80/2M/E7E7E7E701, initial_position: [0.0, 0.0, 0.0]}
  cf2: {uri: radio://0/80/2M/E7E7E7E702, initial_position: [1.0, 0.0, 0.0]}
  cf3: {uri: radio://0/80/2M/E7E7E7E703, initial_position: [-1.0, 0.0, 0.0]}
  cf4: {uri: radio://0/80/2M/E7E7E7E704, initial_position: [0.0, 1.0, 0.0], enabled: false}
phases:
  - {name: one, pattern: circle}
events:
  - {at_s: 5.0, kill: [cf1, cf3]}
  - {at_s: 6.0, kill: [cf2], mode: crash}
