# Gate: 4 drones in a triangle (about 2 m apart) fly through a 5 m gate, two pairs of
# pillars, while dynamic obstacles pass back and forth parallel to the gate on its
# entry and exit sides. Zero collisions. Paper, "Outdoor Swarm Navigation Experiment"
# (there 4 custom quadrotors outdoors; here Crazyflies in the sim).
name: gate
description: a triangle of 4 drones flies through a 5 m gate between moving obstacles.

arena:
  bounds: [-7.0, -3.5, 7.0, 3.5]
  ceiling: 3.0

clock: {mode: lockstep, planner_hz: 10, physics_hz: 480}

drivers:
  sim: true
  radio: {driver: mock}      # one dongle, derived from the URIs (channel 80, 2M)
  mocap: {source: sim, rate_hz: 120, noise_std_m: 0.002, dropout: 0.01}

takeoff: {height: 1.2, duration_s: 2.5}

robots:
  cf1: {uri: radio://0/80/2M/E7E7E7E701, initial_position: [-5.2, -1.0, 0.0]}
  cf2: {uri: radio://0/80/2M/E7E7E7E702, initial_position: [-5.2, 1.0, 0.0]}
  cf3: {uri: radio://0/80/2M/E7E7E7E703, initial_position: [-3.3, 0.0, 0.0]}
  cf4: {uri: radio://0/80/2M/E7E7E7E704, initial_position: [-4.6, 0.0, 0.0]}

planner:                    # groundstation.planner.PlannerConfig (docs/planner.md); unset keys keep its defaults
  samples: 1024
  horizon: 15
  dt: 0.1
  agent_radius: 0.2
  dynamics: {model: double_integrator, max_speed: 1.0, max_accel: 2.0}
  collision: {potential: cvar, alpha: 0.9, margin: 0.3, kappa_1: 50.0, kappa_2: 1000.0}   # uncertainty-aware
                            # avoidance of what mocap tracks, keeping 0.3 m clear of contact

# The triangle has a 3.5 m side and points along +x: 4 drones spread in it about 2 m apart.
phases:
  - name: form
    pattern: {name: triangle, size: 3.5, rotation: -90}
    centre: [-4.5, 0.0]
    trigger: {type: converged, coverage: 0.9, hold_s: 1.0}
    timeout_s: 30
  - name: through-gate
    pattern: {name: triangle, size: 3.5, rotation: -90}
    path: [[-4.5, 0.0], [4.5, 0.0]]
    speed: 0.3                # 30 s along the path
    trigger: {type: waypoint}
    timeout_s: 60

obstacles:
  static:                     # inner pillars 5 m apart (edge to edge), outer ones close the sides
    - {name: gate-north, centre: [0.0, 2.75], radius: 0.25}
    - {name: gate-north-outer, centre: [0.0, 3.3], radius: 0.25}
    - {name: gate-south, centre: [0.0, -2.75], radius: 0.25}
    - {name: gate-south-outer, centre: [0.0, -3.3], radius: 0.25}
  dynamic:                    # parallel to the gate (along y), before and after it
    - {name: entry, centre: [-2.0, 0.0], radius: 0.2, amplitude: 2.0, direction: [0.0, 1.0], speed: 0.8, phase: 0.0}
    - {name: exit, centre: [2.0, 0.0], radius: 0.2, amplitude: 2.0, direction: [0.0, 1.0], speed: 0.8, phase: 3.14159}
