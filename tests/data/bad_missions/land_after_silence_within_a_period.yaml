# the radio manager checks the silence before a tick's setpoints come: 0.1 s at 10 Hz landed every drone at once
# field: drivers.radio.land_after_silence_s
# message: expected 0 (never) or at least 0.5 s
name: bad
arena: {size: [4.0, 4.0], ceiling: 2.5}
clock: {mode: realtime, planner_hz: 10}
drivers:
  sim: false
  radio: {driver: cflib, land_after_silence_s: 0.1}
  mocap: {source: external}
robots:
  cf1: {uri: radio://0/80/2M/E7E7E7E701, initial_position: [0.0, 0.0, 0.0]}
  cf2: {uri: radio://0/80/2M/E7E7E7E702, initial_position: [1.0, 0.0, 0.0]}
phases:
  - {name: one, pattern: circle}
