# lockstep with real drones: nobody holds the clock
# field: clock.mode
# message: lockstep needs the sim
name: bad
arena: {size: [4.0, 4.0], ceiling: 2.5}
clock: {mode: lockstep}
robots:
  cf1: {uri: radio://0/80/2M/E7E7E7E701, initial_position: [0.0, 0.0, 0.0]}
  cf2: {uri: radio://0/80/2M/E7E7E7E702, initial_position: [1.0, 0.0, 0.0]}
phases:
  - {name: one, pattern: circle}
drivers: {sim: false, radio: {driver: cflib}, mocap: {source: external}}
