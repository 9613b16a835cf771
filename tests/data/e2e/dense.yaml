# Six drones start 0.6-0.7 m apart (inside the 0.7 m the collision term keeps) and re-form twice, so that
# every tick each one plans on its neighbours' shared plans, and one lands by kill-agent in the second phase
# (its disc, its revoke when low, the swarm without it): the reproducibility test's mission.
name: e2e_dense
description: 6 drones packed close form a circle, then a square, each planning around the others (end-to-end tests).

arena: {size: [4.0, 4.0], ceiling: 2.0}
clock: {mode: lockstep, planner_hz: 10, physics_hz: 240}
drivers:
  sim: true
  radio: {driver: mock}
  mocap: {source: sim, rate_hz: 120, noise_std_m: 0.001}
area_per_agent: 0.3
takeoff: {height: 1.0, duration_s: 2.0}

robots:
  cf1: {uri: radio://0/80/2M/E7E7E7E701, initial_position: [-0.6, -0.35, 0.0]}
  cf2: {uri: radio://0/80/2M/E7E7E7E702, initial_position: [0.0, -0.35, 0.0]}
  cf3: {uri: radio://0/80/2M/E7E7E7E703, initial_position: [0.6, -0.35, 0.0]}
  cf4: {uri: radio://0/80/2M/E7E7E7E704, initial_position: [-0.6, 0.35, 0.0]}
  cf5: {uri: radio://0/80/2M/E7E7E7E705, initial_position: [0.0, 0.35, 0.0]}
  cf6: {uri: radio://0/80/2M/E7E7E7E706, initial_position: [0.6, 0.35, 0.0]}

planner:
  samples: 128
  horizon: 10
  dt: 0.1
  dynamics: {model: double_integrator, max_speed: 1.0, max_accel: 2.0}
  collision: {potential: distance, margin: 0.3, gain: 1000.0}

phases:
  - name: circle
    pattern: circle
    centre: [0.8, 0.0]
    trigger: {type: timeout, after_s: 5.0}
  - name: square
    pattern: square
    centre: [-0.8, 0.0]
    trigger: {type: timeout, after_s: 5.0}

events:
  - at_s: 6.5
    kill: [cf2]
    mode: land
