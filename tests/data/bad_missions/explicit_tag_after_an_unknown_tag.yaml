# PyYAML builds collections late: the scalar that broke construction may follow an unknown tag, whose own
# ConstructorError then escaped while the broken scalar was searched for
# message: YAML value not readable as !!int: '-'
name: bad
extra: [!foo x]
area_per_agent: !!int '-'
arena: {size: [4.0, 4.0], ceiling: 2.5}
robots:
  cf1: {uri: radio://0/80/2M/E7E7E7E701, initial_position: [0.0, 0.0, 0.0]}
  cf2: {uri: radio://0/80/2M/E7E7E7E702, initial_position: [1.0, 0.0, 0.0]}
phases:
  - {name: one, pattern: circle}
