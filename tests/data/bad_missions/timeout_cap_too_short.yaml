# a safety cap that ends the phase before its timeout trigger
# field: phases[0].timeout_s
# message: ends the phase before its trigger
name: bad
arena: {size: [4.0, 4.0], ceiling: 2.5}
robots:
  cf1: {uri: radio://0/80/2M/E7E7E7E701, initial_position: [0.0, 0.0, 0.0]}
  cf2: {uri: radio://0/80/2M/E7E7E7E702, initial_position: [1.0, 0.0, 0.0]}
phases:
  - {name: one, pattern: circle, trigger: {type: timeout, after_s: 20}, timeout_s: 10}
