# a phase may change the energy gains only: the horizon shapes every planner tensor and every shared plan
# field: phases[1].planner.horizon
# message: expected one of boundary, attraction, repulsion, control_effort, velocity
name: bad
arena: {size: [4.0, 4.0], ceiling: 2.5}
robots:
  cf1: {uri: radio://0/80/2M/E7E7E7E701, initial_position: [0.0, 0.0, 0.0]}
  cf2: {uri: radio://0/80/2M/E7E7E7E702, initial_position: [1.0, 0.0, 0.0]}
phases:
  - {name: one, pattern: circle}
  - name: two
    pattern: square
    planner: {horizon: 10}
