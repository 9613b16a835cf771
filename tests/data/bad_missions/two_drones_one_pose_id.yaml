# a Crazyflie applies the packed external pose whose id is its address's last byte: two drones with one last
# byte on one channel each fly on the other's pose (the sim showed cf1 estimating cf2's position)
# field: robots.cf2.uri
# message: the address's last byte 01 is cf1's too
name: bad
arena: {size: [4.0, 4.0], ceiling: 2.5}
robots:
  cf1: {uri: radio://0/80/2M/E7E7E7E701, initial_position: [0.0, 0.0, 0.0]}
  cf2: {uri: radio://0/80/2M/E7E7E7E801, initial_position: [1.0, 0.0, 0.0]}
phases:
  - {name: one, pattern: circle}
