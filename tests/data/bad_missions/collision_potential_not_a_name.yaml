# a list where the potential's name belongs (unhashable: a traceback)
# field: planner.collision.potential
# message: expected a potential name, found list
name: bad
arena: {size: [4.0, 4.0], ceiling: 2.5}
robots:
  cf1: {uri: radio://0/80/2M/E7E7E7E701, initial_position: [0.0, 0.0, 0.0]}
  cf2: {uri: radio://0/80/2M/E7E7E7E702, initial_position: [1.0, 0.0, 0.0]}
phases:
  - {name: one, pattern: circle}
planner: {collision: {potential: [cvar]}}
