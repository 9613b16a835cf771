# a ground-side land after the firmware has stopped the motors (2 s without setpoints) would come too late
# field: drivers.radio.land_after_silence_s
# message: < 2
name: bad
arena: {size: [4.0, 4.0], ceiling: 2.5}
drivers:
  sim: false
  radio: {driver: cflib, land_after_silence_s: 2.5}
  mocap: {source: external}
robots:
  cf1: {uri: radio://0/80/2M/E7E7E7E701, initial_position: [0.0, 0.0, 0.0]}
  cf2: {uri: radio://0/80/2M/E7E7E7E702, initial_position: [1.0, 0.0, 0.0]}
phases:
  - {name: one, pattern: circle}
