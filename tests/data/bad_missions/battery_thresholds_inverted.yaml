# the landing voltage above the warning one
# field: robot_types.small.battery.voltage_critical
# message: expected a voltage under voltage_warning
name: bad
arena: {size: [4.0, 4.0], ceiling: 2.5}
robot_types: {small: {battery: {voltage_warning: 3.0, voltage_critical: 3.9}}}
robots:
  cf1: {uri: radio://0/80/2M/E7E7E7E701, initial_position: [0.0, 0.0, 0.0], type: small}
phases:
  - {name: one, pattern: circle}
