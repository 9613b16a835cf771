# two disjoint circles intersected: no area to form
# field: phases[0].pattern
# message: the pattern is empty
name: bad
arena: {size: [4.0, 4.0], ceiling: 2.5}
robots:
  cf1: {uri: radio://0/80/2M/E7E7E7E701, initial_position: [0.0, 0.0, 0.0]}
  cf2: {uri: radio://0/80/2M/E7E7E7E702, initial_position: [1.0, 0.0, 0.0]}
phases:
  - name: one
    pattern: {intersection: [{name: circle, size: 1.0, centre: [-1.0, 0.0]}, {name: circle, size: 1.0, centre: [1.0, 0.0]}], scale: 1.0}
