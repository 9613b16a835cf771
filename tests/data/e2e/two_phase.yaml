# End-to-end test mission (tests/test_e2e_*.py): 6 drones, a circle then a square, each phase
# ending on convergence. A light planner (K = 128, H = 10) so that a run takes seconds on 2 cores.
name: e2e_two_phase
description: 6 drones form a circle, then a square (end-to-end tests).

arena: {size: [4.0, 4.0], ceiling: 2.0}
clock: {mode: lockstep, planner_hz: 10, physics_hz: 240}
drivers:
  sim: true
  radio: {driver: mock}
  mocap: {source: sim, rate_hz: 120, noise_std_m: 0.001}
area_per_agent: 0.35
takeoff: {height: 1.0, duration_s: 2.0}
workers: {on_death: land}

robots:
  cf1: {uri: radio://0/80/2M/E7E7E7E701, initial_position: [1.200, 0.000, 0.0]}
  cf2: {uri: radio://0/80/2M/E7E7E7E702, initial_position: [0.600, 1.039, 0.0]}
  cf3: {uri: radio://0/80/2M/E7E7E7E703, initial_position: [-0.600, 1.039, 0.0]}
  cf4: {uri: radio://0/80/2M/E7E7E7E704, initial_position: [-1.200, 0.000, 0.0]}
  cf5: {uri: radio://0/80/2M/E7E7E7E705, initial_position: [-0.600, -1.039, 0.0]}
  cf6: {uri: radio://0/80/2M/E7E7E7E706, initial_position: [0.600, -1.039, 0.0]}

planner:
  samples: 128
  horizon: 10
  dt: 0.1
  dynamics: {model: double_integrator, max_speed: 1.0, max_accel: 2.0}
  collision: {potential: distance, margin: 0.3, gain: 1000.0}

phases:
  - name: circle
    pattern: circle
    trigger: {type: converged, coverage: 0.9, hold_s: 1.0}
    timeout_s: 25
  - name: square
    pattern: square
    trigger: {type: converged, coverage: 0.9, hold_s: 1.0}
    timeout_s: 25
