# the drones' CRTP-over-UDP ports run past the last port
# field: drivers.udp_base_port
# message: past 65535
name: bad
arena: {size: [4.0, 4.0], ceiling: 2.5}
drivers: {udp_base_port: 65535}
robots:
  cf1: {uri: radio://0/80/2M/E7E7E7E701, initial_position: [0.0, 0.0, 0.0]}
  cf2: {uri: radio://0/80/2M/E7E7E7E702, initial_position: [1.0, 0.0, 0.0]}
phases:
  - {name: one, pattern: circle}
