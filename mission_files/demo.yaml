# Demo: 6 simulated Crazyflies, two short phases. The quickest first run:
#   gs validate mission_files/demo.yaml && gs launch mission_files/demo.yaml
name: demo
description: a quick first run - 6 drones form a circle, then a square.

arena:
  size: [4.0, 4.0]
  ceiling: 2.0

clock: {mode: lockstep, planner_hz: 10, physics_hz: 480}   # realtime for a live show on a fast machine

drivers:
  sim: true
  radio: {driver: mock}
  mocap: {source: sim, rate_hz: 120, noise_std_m: 0.001}

area_per_agent: 0.35

takeoff: {height: 1.0, duration_s: 2.0}

robots:
  cf1: {uri: radio://0/80/2M/E7E7E7E701, initial_position: [1.200, 0.000, 0.0]}
  cf2: {uri: radio://0/80/2M/E7E7E7E702, initial_position: [0.600, 1.039, 0.0]}
  cf3: {uri: radio://0/80/2M/E7E7E7E703, initial_position: [-0.600, 1.039, 0.0]}
  cf4: {uri: radio://0/80/2M/E7E7E7E704, initial_position: [-1.200, 0.000, 0.0]}
  cf5: {uri: radio://0/80/2M/E7E7E7E705, initial_position: [-0.600, -1.039, 0.0]}
  cf6: {uri: radio://0/80/2M/E7E7E7E706, initial_position: [0.600, -1.039, 0.0]}

planner:                    # groundstation.planner.PlannerConfig (docs/planner.md); unset keys keep its defaults
  samples: 512              # a light setting for a first run on a laptop
  horizon: 15
  dt: 0.1

phases:
  - name: circle
    pattern: circle
    trigger: {type: converged, coverage: 0.9, hold_s: 1.0}
    timeout_s: 20
  - name: square
    pattern: square
    trigger: {type: converged, coverage: 0.9, hold_s: 1.0}
    timeout_s: 20
