# a start timeout (how long the first lockstep tick is held for the takeoff) below zero
# field: clock.start_timeout_s
# message: expected a positive number, found -1
name: bad
arena: {size: [4.0, 4.0], ceiling: 2.5}
robots:
  cf1: {uri: radio://0/80/2M/E7E7E7E701, initial_position: [0.0, 0.0, 0.0]}
  cf2: {uri: radio://0/80/2M/E7E7E7E702, initial_position: [1.0, 0.0, 0.0]}
phases:
  - {name: one, pattern: circle}
clock: {mode: lockstep, start_timeout_s: -1}
