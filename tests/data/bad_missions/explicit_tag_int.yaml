# an explicit YAML tag on text not of its kind made PyYAML's constructor raise (a traceback, and the files after it
# on gs validate's command line were not checked)
# message: YAML value not readable as !!int
name: bad
arena: {size: [4.0, 4.0], ceiling: 2.5}
clock: {planner_hz: !!int '-'}
robots:
  cf1: {uri: radio://0/80/2M/E7E7E7E701, initial_position: [0.0, 0.0, 0.0]}
  cf2: {uri: radio://0/80/2M/E7E7E7E702, initial_position: [1.0, 0.0, 0.0]}
phases:
  - {name: one, pattern: circle}
