# Crossing: 12 Crazyflies in two groups of 6 start in opposite corners of a 5 x 5 m arena
# and swap corners, passing through each other. The groups never exchange plans: each
# sees the other only through motion capture, as dynamic obstacles (plan keys carry the
# group: swarm/<group>/<id>/plan). Minimum distance must stay above 0.4 m (paper: 0.498 m).
# Paper, Real-World Experiments, "Swarm Crossing Experiment".
name: crossing
description: two groups of 6 swap corners of a 5 x 5 m arena without talking to each other.

arena:
  bounds: [-2.5, -2.5, 2.5, 2.5]
  ceiling: 2.5

clock: {mode: lockstep, planner_hz: 10, physics_hz: 480}

drivers:
  sim: true
  radio:
    driver: mock
    radios:
      - {id: 0, channel: 80, datarate: 2M}
      - {id: 1, channel: 90, datarate: 2M}
  mocap: {source: sim, rate_hz: 120, noise_std_m: 0.001, dropout: 0.005}

area_per_agent: 0.6         # a circle of 3.6 m^2 (2.14 m across) per group: six drones fit with the 0.7 m
                            # the collision term keeps plus the CVaR term's growing uncertainty (0.4 m^2
                            # left two of six outside the circle)

takeoff: {height: 1.0, duration_s: 2.5}

groups:
  red:  {description: starts in the south-west corner}
  blue: {description: starts in the north-east corner}

robots:
  cf1:  {uri: radio://0/80/2M/E7E7E7E701, initial_position: [-2.1, -1.8, 0.0], group: red}
  cf2:  {uri: radio://0/80/2M/E7E7E7E702, initial_position: [-1.5, -1.8, 0.0], group: red}
  cf3:  {uri: radio://0/80/2M/E7E7E7E703, initial_position: [-0.9, -1.8, 0.0], group: red}
  cf4:  {uri: radio://0/80/2M/E7E7E7E704, initial_position: [-2.1, -1.2, 0.0], group: red}
  cf5:  {uri: radio://0/80/2M/E7E7E7E705, initial_position: [-1.5, -1.2, 0.0], group: red}
  cf6:  {uri: radio://0/80/2M/E7E7E7E706, initial_position: [-0.9, -1.2, 0.0], group: red}
  cf7:  {uri: radio://1/90/2M/E7E7E7E707, initial_position: [2.1, 1.8, 0.0], group: blue}
  cf8:  {uri: radio://1/90/2M/E7E7E7E708, initial_position: [1.5, 1.8, 0.0], group: blue}
  cf9:  {uri: radio://1/90/2M/E7E7E7E709, initial_position: [0.9, 1.8, 0.0], group: blue}
  cf10: {uri: radio://1/90/2M/E7E7E7E70A, initial_position: [2.1, 1.2, 0.0], group: blue}
  cf11: {uri: radio://1/90/2M/E7E7E7E70B, initial_position: [1.5, 1.2, 0.0], group: blue}
  cf12: {uri: radio://1/90/2M/E7E7E7E70C, initial_position: [0.9, 1.2, 0.0], group: blue}

planner:                    # groundstation.planner.PlannerConfig (docs/planner.md); unset keys keep its defaults
  samples: 1024
  horizon: 15
  dt: 0.1
  agent_radius: 0.2
  dynamics: {model: double_integrator, max_speed: 1.0, max_accel: 2.0}
  collision: {potential: cvar, alpha: 0.9, margin: 0.3, kappa_1: 50.0, kappa_2: 1000.0}   # uncertainty-aware
                            # avoidance of what mocap tracks, keeping 0.3 m clear of contact

prediction:
  # as in sysu.yaml: a neighbour re-plans every 0.1 s from where it is, so its shared plan is rolled forward
  # with little growth; with the default (acceleration_std 1.0) the CVaR risk inside each group pushed two of
  # its six drones out of the circle and the form phase hit its 30 s cap (session 12: coverage 0.942, pattern
  # score 0.67; with these settings it converged 1.6 s after it started)
  neighbours: {acceleration_std: 0.1, position_std: 0.02, velocity_std: 0.02}

phases:
  - name: form
    pattern: circle
    groups:
      red:  {centre: [-1.3, -1.3]}
      blue: {centre: [1.3, 1.3]}
    trigger: {type: converged, coverage: 0.9, hold_s: 1.0}
    timeout_s: 30
  - name: cross
    pattern: circle
    groups:
      red:  {centre: [1.3, 1.3]}
      blue: {centre: [-1.3, -1.3]}
    trigger: {type: converged, coverage: 0.9, hold_s: 2.0}
    timeout_s: 40
