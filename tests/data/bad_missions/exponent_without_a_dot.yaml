# YAML 1.1 (PyYAML) reads 1e3 as text: the error says how to write it
# field: clock.physics_hz
# message: found the text '1e3' (YAML reads an exponent without a dot as text: write 1.0e+3)
name: bad
arena: {size: [4.0, 4.0], ceiling: 2.5}
clock: {planner_hz: 10, physics_hz: 1e3}
robots:
  cf1: {uri: radio://0/80/2M/E7E7E7E701, initial_position: [0.0, 0.0, 0.0]}
  cf2: {uri: radio://0/80/2M/E7E7E7E702, initial_position: [1.0, 0.0, 0.0]}
phases:
  - {name: one, pattern: circle}
