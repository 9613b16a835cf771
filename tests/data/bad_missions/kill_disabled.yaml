# killing a disabled drone
# field: events[0].kill[0]
# message: cannot kill 'cf3': disabled
name: bad
arena: {size: [4.0, 4.0], ceiling: 2.5}
robots:
  cf1: {uri: radio://0/80/2M/E7E7E7E701, initial_position: [0.0, 0.0, 0.0]}
  cf2: {uri: radio://0/80/2M/E7E7E7E702, initial_position: [1.0, 0.0, 0.0]}
  cf3: {uri: radio://0/80/2M/E7E7E7E703, initial_position: [-1.0, 0.0, 0.0], enabled: false}
phases:
  - {name: one, pattern: circle}
events:
  - {at_s: 5.0, kill: [cf3]}
