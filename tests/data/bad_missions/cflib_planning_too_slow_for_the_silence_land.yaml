# with cflib the radio lands a drone after 1 s without setpoints: at 1 Hz planning that is every drone, every tick
# field: drivers.radio.land_after_silence_s
# message: 3 planning periods at clock.planner_hz 1 are 3 s, past the 2 s after which a Crazyflie stops its motors: plan faster than 1.5 Hz
name: bad
arena: {size: [4.0, 4.0], ceiling: 2.5}
clock: {mode: realtime, planner_hz: 1, physics_hz: 480}
drivers:
  sim: false
  radio: {driver: cflib}
  mocap: {source: external}
robots:
  cf1: {uri: radio://0/80/2M/E7E7E7E701, initial_position: [0.0, 0.0, 0.0]}
  cf2: {uri: radio://0/80/2M/E7E7E7E702, initial_position: [1.0, 0.0, 0.0]}
phases:
  - {name: one, pattern: circle}
