# End-to-end test mission (tests/test_e2e_crossing.py): two groups of 2 swap sides through each other
# without sharing plans; each sees the other only through motion capture (obstacles/<group>/tracks).
name: e2e_crossing
description: red and blue (2 drones each) swap sides without talking to each other (end-to-end tests).

arena: {size: [4.5, 3.0], ceiling: 2.0}
clock: {mode: lockstep, planner_hz: 10, physics_hz: 240}
drivers:
  sim: true
  radio: {driver: mock}
  mocap: {source: sim, rate_hz: 120, noise_std_m: 0.001}
area_per_agent: 0.35
takeoff: {height: 1.0, duration_s: 2.0}
groups:
  red: {description: starts on the left}
  blue: {description: starts on the right}

robots:
  cf1: {uri: radio://0/80/2M/E7E7E7E701, initial_position: [-1.5, -0.4, 0.0], group: red}
  cf2: {uri: radio://0/80/2M/E7E7E7E702, initial_position: [-1.5, 0.4, 0.0], group: red}
  cf3: {uri: radio://0/80/2M/E7E7E7E703, initial_position: [1.5, -0.4, 0.0], group: blue}
  cf4: {uri: radio://0/80/2M/E7E7E7E704, initial_position: [1.5, 0.4, 0.0], group: blue}

planner:
  samples: 128
  horizon: 10
  dt: 0.1
  dynamics: {model: double_integrator, max_speed: 1.0, max_accel: 2.0}
  collision: {potential: distance, margin: 0.3, gain: 1000.0}

phases:
  - name: swap
    pattern: circle
    groups:
      red: {centre: [1.3, 0.0]}
      blue: {centre: [-1.3, 0.0]}
    trigger: {type: converged, coverage: 0.8, hold_s: 1.0}   # two drones cover at most ~0.87 of their circle
    timeout_s: 30
