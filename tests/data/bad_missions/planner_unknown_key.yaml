# a planner setting that does not exist (checked by PlannerConfig)
# field: planner.sampels
# message: unknown setting (did you mean 'samples'?)
name: bad
arena: {size: [4.0, 4.0], ceiling: 2.5}
robots:
  cf1: {uri: radio://0/80/2M/E7E7E7E701, initial_position: [0.0, 0.0, 0.0]}
  cf2: {uri: radio://0/80/2M/E7E7E7E702, initial_position: [1.0, 0.0, 0.0]}
phases:
  - {name: one, pattern: circle}
planner:
  sampels: 1024
