# one group's centre puts its pattern beyond the arena's edge
# field: phases[0].groups.red.centre
# message: (group 'red', 1 drone), outside the arena
name: bad
arena: {size: [4.0, 4.0], ceiling: 2.5}
robots:
  cf1: {uri: radio://0/80/2M/E7E7E7E701, initial_position: [0.0, 0.0, 0.0], group: red}
  cf2: {uri: radio://0/80/2M/E7E7E7E702, initial_position: [1.0, 0.0, 0.0], group: blue}
phases:
  - name: one
    pattern: circle
    groups:
      red: {centre: [1.9, 0.0]}
      blue: {centre: [-1.0, 0.0]}
