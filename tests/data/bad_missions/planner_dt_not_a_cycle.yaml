# a plan step of 0.05 s at 10 Hz planning: the warm start and the neighbours' plans would move on by half a cycle
# field: planner.dt
# message: expected 0.1 s, one planning cycle (1 / clock.planner_hz, 10 Hz)
name: bad
arena: {size: [4.0, 4.0], ceiling: 2.5}
clock: {planner_hz: 10}
robots:
  cf1: {uri: radio://0/80/2M/E7E7E7E701, initial_position: [0.0, 0.0, 0.0]}
  cf2: {uri: radio://0/80/2M/E7E7E7E702, initial_position: [1.0, 0.0, 0.0]}
planner: {dt: 0.05}
phases:
  - {name: one, pattern: circle}
