# A-E-R-O: 15 Crazyflies take off from a circle and form the letters A, E, R, O,
# each phase ending once the formation has converged (paper, Real-World Experiments,
# "Formation Transition Experiment"). Reference: docs/missions.md.
name: aero
description: 15 drones from a circle through the letters A, E, R and O, each after convergence.

arena:
  size: [6.0, 6.0]          # m, centred on the origin
  floor: 0.0
  ceiling: 2.5

clock:
  mode: lockstep            # the sim waits for every living worker each tick
  planner_hz: 10            # dt = 0.1 s
  physics_hz: 480

drivers:
  sim: true
  radio:
    driver: mock
    radios:                 # five drones per Crazyradio: unicast streaming to more adds latency
      - {id: 0, channel: 80, datarate: 2M, latency_ms: 2.0, jitter_ms: 0.5}
      - {id: 1, channel: 90, datarate: 2M, latency_ms: 2.0, jitter_ms: 0.5}
      - {id: 2, channel: 100, datarate: 2M, latency_ms: 2.0, jitter_ms: 0.5}
  mocap:
    source: sim
    rate_hz: 120
    noise_std_m: 0.001
    dropout: 0.005
  udp_base_port: 19850

# Indoors, 0.6 m^2 per drone (the simulation protocol) would not fit the lab:
# 0.4 m^2 gives a hexagonal spacing of 0.68 m, room for the 0.7 m the collision term keeps
# (0.3 m^2, 0.59 m, left the planners too little room: drones touched in the runtime).
area_per_agent: 0.4

takeoff:
  height: 1.0
  duration_s: 2.5

workers:
  on_death: redispatch
  lease_ms: 1000

robots:                     # on a circle of radius 2.2 m
  cf1:  {uri: radio://0/80/2M/E7E7E7E701, initial_position: [2.200, 0.000, 0.0]}
  cf2:  {uri: radio://0/80/2M/E7E7E7E702, initial_position: [2.010, 0.895, 0.0]}
  cf3:  {uri: radio://0/80/2M/E7E7E7E703, initial_position: [1.472, 1.635, 0.0]}
  cf4:  {uri: radio://0/80/2M/E7E7E7E704, initial_position: [0.680, 2.092, 0.0]}
  cf5:  {uri: radio://0/80/2M/E7E7E7E705, initial_position: [-0.230, 2.188, 0.0]}
  cf6:  {uri: radio://1/90/2M/E7E7E7E706, initial_position: [-1.100, 1.905, 0.0]}
  cf7:  {uri: radio://1/90/2M/E7E7E7E707, initial_position: [-1.780, 1.293, 0.0]}
  cf8:  {uri: radio://1/90/2M/E7E7E7E708, initial_position: [-2.152, 0.457, 0.0]}
  cf9:  {uri: radio://1/90/2M/E7E7E7E709, initial_position: [-2.152, -0.457, 0.0]}
  cf10: {uri: radio://1/90/2M/E7E7E7E70A, initial_position: [-1.780, -1.293, 0.0]}
  cf11: {uri: radio://2/100/2M/E7E7E7E70B, initial_position: [-1.100, -1.905, 0.0]}
  cf12: {uri: radio://2/100/2M/E7E7E7E70C, initial_position: [-0.230, -2.188, 0.0]}
  cf13: {uri: radio://2/100/2M/E7E7E7E70D, initial_position: [0.680, -2.092, 0.0]}
  cf14: {uri: radio://2/100/2M/E7E7E7E70E, initial_position: [1.472, -1.635, 0.0]}
  cf15: {uri: radio://2/100/2M/E7E7E7E70F, initial_position: [2.010, -0.895, 0.0]}

planner:                    # groundstation.planner.PlannerConfig (docs/planner.md); unset keys keep its defaults
  samples: 1024             # K, the runtime's swarm setting
  horizon: 15               # H
  dt: 0.1                   # = 1 / clock.planner_hz
  agent_radius: 0.2
  dynamics: {model: double_integrator, max_speed: 1.0, max_accel: 2.0}
  collision: {potential: distance, margin: 0.3, gain: 1000.0}   # keep 0.3 m clear of the 0.4 m contact

phases:
  - name: A
    pattern: A              # sized to 15 x 0.4 = 6 m^2
    trigger: {type: converged, coverage: 0.9, hold_s: 2.0}
    timeout_s: 60
  - name: E
    pattern: E
    trigger: {type: converged, coverage: 0.9, hold_s: 2.0}
    timeout_s: 60
  - name: R
    pattern: R
    trigger: {type: converged, coverage: 0.9, hold_s: 2.0}
    timeout_s: 60
  - name: O
    pattern: O
    trigger: {type: converged, coverage: 0.9, hold_s: 2.0}
    timeout_s: 60
