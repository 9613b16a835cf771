# per-group changes for a group no robot is in
# field: phases[0].groups.blue
# message: no enabled robot is in group 'blue'
name: bad
arena: {size: [4.0, 4.0], ceiling: 2.5}
robots:
  cf1: {uri: radio://0/80/2M/E7E7E7E701, initial_position: [0.0, 0.0, 0.0]}
  cf2: {uri: radio://0/80/2M/E7E7E7E702, initial_position: [1.0, 0.0, 0.0]}
phases:
  - name: one
    pattern: circle
    groups:
      blue: {centre: [1.0, 1.0]}
