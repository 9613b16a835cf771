# a phase's gain is checked by the same rules as the mission's planner section
# field: phases[0].planner.repulsion.gain
# message: expected a number >= 0, found -3.0
name: bad
arena: {size: [4.0, 4.0], ceiling: 2.5}
robots:
  cf1: {uri: radio://0/80/2M/E7E7E7E701, initial_position: [0.0, 0.0, 0.0]}
  cf2: {uri: radio://0/80/2M/E7E7E7E702, initial_position: [1.0, 0.0, 0.0]}
phases:
  - name: one
    pattern: circle
    planner:
      repulsion: {gain: -3}
