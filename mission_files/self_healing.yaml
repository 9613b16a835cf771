# Self-healing: 15 Crazyflies form an A; at t = 7.5 s four of them are commanded to land
# (kill-agent) and the other 11 re-cover the pattern, which shrinks with them
# (elastic sizing s = sqrt(N / N_ref)). Paper, Real-World Experiments, "Self-Healing Experiment".
name: self_healing
description: 15 drones in A; four land at t = 7.5 s and the remaining 11 re-cover the shrunken A.

arena:
  size: [6.0, 6.0]
  ceiling: 2.5

clock: {mode: lockstep, planner_hz: 10, physics_hz: 480}

drivers:
  sim: true
  radio:
    driver: mock
    radios:
      - {id: 0, channel: 80, datarate: 2M}
      - {id: 1, channel: 90, datarate: 2M}
      - {id: 2, channel: 100, datarate: 2M}
  mocap: {source: sim, rate_hz: 120, noise_std_m: 0.001, dropout: 0.005}

area_per_agent: 0.4         # 6 m^2 of A for 15 drones, 4.4 m^2 after the loss (0.3 left too little room: see aero.yaml)

takeoff: {height: 1.0, duration_s: 2.5}

workers: {on_death: land, lease_ms: 1000}

robots:                     # on a circle of radius 2.2 m, as in aero.yaml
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
    pattern: A
    trigger: {type: timeout, after_s: 20.0}     # 7.5 s before the loss, 12.5 s to heal

events:
  - at_s: 7.5
    kill: [cf3, cf7, cf11, cf14]
    mode: land
