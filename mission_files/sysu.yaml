# S-Y-S-U: 30 drones carry a moving pattern along a 120 x 20 m corridor with 15 static
# obstacles, changing shape S -> Y -> S -> U each time the pattern centre reaches a
# waypoint (paper, "Comprehensive Evaluation of the Swarm Pattern Control"; EVALUATION.md
# Experiment 5). Batch bench: gs bench sysu. Reference: docs/moving_and_fixed_wing.md.
name: sysu
description: 30 drones fly S, Y, S, U as moving patterns through 15 static obstacles, switching at waypoints.

arena:
  bounds: [0.0, -10.0, 120.0, 10.0]   # 120 x 20 m
  floor: 0.0
  ceiling: 2.5

clock:
  mode: lockstep
  planner_hz: 10            # dt = 0.1 s
  physics_hz: 480

drivers:
  sim: true
  radio:
    driver: mock
    radios:                 # five drones per Crazyradio
      - {id: 0, channel: 80, datarate: 2M, latency_ms: 2.0, jitter_ms: 0.5}
      - {id: 1, channel: 85, datarate: 2M, latency_ms: 2.0, jitter_ms: 0.5}
      - {id: 2, channel: 90, datarate: 2M, latency_ms: 2.0, jitter_ms: 0.5}
      - {id: 3, channel: 95, datarate: 2M, latency_ms: 2.0, jitter_ms: 0.5}
      - {id: 4, channel: 100, datarate: 2M, latency_ms: 2.0, jitter_ms: 0.5}
      - {id: 5, channel: 105, datarate: 2M, latency_ms: 2.0, jitter_ms: 0.5}
  mocap: {source: sim, rate_hz: 120, noise_std_m: 0.001, dropout: 0.0}

area_per_agent: 0.6         # the simulation protocol: 30 x 0.6 = 18 m^2 per pattern

takeoff: {height: 1.0, duration_s: 2.5}

robots:                     # a 5 x 6 block of 1 m pitch inside the first S
  cf1: {uri: radio://0/80/2M/E7E7E7E701, initial_position: [6.0, -2.5, 0.0]}
  cf2: {uri: radio://0/80/2M/E7E7E7E702, initial_position: [6.0, -1.5, 0.0]}
  cf3: {uri: radio://0/80/2M/E7E7E7E703, initial_position: [6.0, -0.5, 0.0]}
  cf4: {uri: radio://0/80/2M/E7E7E7E704, initial_position: [6.0, 0.5, 0.0]}
  cf5: {uri: radio://0/80/2M/E7E7E7E705, initial_position: [6.0, 1.5, 0.0]}
  cf6: {uri: radio://1/85/2M/E7E7E7E706, initial_position: [6.0, 2.5, 0.0]}
  cf7: {uri: radio://1/85/2M/E7E7E7E707, initial_position: [7.0, -2.5, 0.0]}
  cf8: {uri: radio://1/85/2M/E7E7E7E708, initial_position: [7.0, -1.5, 0.0]}
  cf9: {uri: radio://1/85/2M/E7E7E7E709, initial_position: [7.0, -0.5, 0.0]}
  cf10: {uri: radio://1/85/2M/E7E7E7E70A, initial_position: [7.0, 0.5, 0.0]}
  cf11: {uri: radio://2/90/2M/E7E7E7E70B, initial_position: [7.0, 1.5, 0.0]}
  cf12: {uri: radio://2/90/2M/E7E7E7E70C, initial_position: [7.0, 2.5, 0.0]}
  cf13: {uri: radio://2/90/2M/E7E7E7E70D, initial_position: [8.0, -2.5, 0.0]}
  cf14: {uri: radio://2/90/2M/E7E7E7E70E, initial_position: [8.0, -1.5, 0.0]}
  cf15: {uri: radio://2/90/2M/E7E7E7E70F, initial_position: [8.0, -0.5, 0.0]}
  cf16: {uri: radio://3/95/2M/E7E7E7E710, initial_position: [8.0, 0.5, 0.0]}
  cf17: {uri: radio://3/95/2M/E7E7E7E711, initial_position: [8.0, 1.5, 0.0]}
  cf18: {uri: radio://3/95/2M/E7E7E7E712, initial_position: [8.0, 2.5, 0.0]}
  cf19: {uri: radio://3/95/2M/E7E7E7E713, initial_position: [9.0, -2.5, 0.0]}
  cf20: {uri: radio://3/95/2M/E7E7E7E714, initial_position: [9.0, -1.5, 0.0]}
  cf21: {uri: radio://4/100/2M/E7E7E7E715, initial_position: [9.0, -0.5, 0.0]}
  cf22: {uri: radio://4/100/2M/E7E7E7E716, initial_position: [9.0, 0.5, 0.0]}
  cf23: {uri: radio://4/100/2M/E7E7E7E717, initial_position: [9.0, 1.5, 0.0]}
  cf24: {uri: radio://4/100/2M/E7E7E7E718, initial_position: [9.0, 2.5, 0.0]}
  cf25: {uri: radio://4/100/2M/E7E7E7E719, initial_position: [10.0, -2.5, 0.0]}
  cf26: {uri: radio://5/105/2M/E7E7E7E71A, initial_position: [10.0, -1.5, 0.0]}
  cf27: {uri: radio://5/105/2M/E7E7E7E71B, initial_position: [10.0, -0.5, 0.0]}
  cf28: {uri: radio://5/105/2M/E7E7E7E71C, initial_position: [10.0, 0.5, 0.0]}
  cf29: {uri: radio://5/105/2M/E7E7E7E71D, initial_position: [10.0, 1.5, 0.0]}
  cf30: {uri: radio://5/105/2M/E7E7E7E71E, initial_position: [10.0, 2.5, 0.0]}

planner:
  samples: 256              # K (modest: 30 agents x 1050 steps in the batch bench)
  # H 10, not the paper's 15: a neighbour's shared plan spreads (its covariance grows) along the horizon and the CVaR
  # tail then holds the drones apart; in the U's narrow strokes H 10 covers 99.78 % against 99.54 at H 15 (U alone,
  # 6 trials, results.md)
  horizon: 10               # H
  dt: 0.1                   # = 1 / clock.planner_hz
  temperature: 0.05
  noise_std: [1.0, 1.0]      # with the repulsion below: U 99.4 -> 99.7 % in gs bench sysu (1.5 before; results.md)
  agent_radius: 0.2
  # neighbour repulsion spreads each stroke's two rows of drones towards its edges, where the U's cover discs failed
  # to meet (gain 2, the planner's default; the U phase below pushes harder)
  energies: [boundary, attraction, repulsion, control_effort, velocity]
  repulsion: {gain: 2.0, bandwidth: 0.6}
  dynamics: {model: double_integrator, max_speed: 2.0, max_accel: 3.0}   # the pattern travels at 0.9-1.0 m/s
  # r_occupy just under the coverage metric's r_cover (0.58 m at 0.6 m^2 per drone), so that every point the
  # metric counts as uncovered attracts. A 0.2 m boundary margin: with the repulsion pressing the two rows of a
  # stroke outwards, the margin is where they stop, and 0.2 m holds them where their cover discs reach the edges
  # and still meet between the rows (0.05 and 0.27 m left slivers, results.md). Gain 6, because the Y leaves about
  # two thirds of the drones in its upper half and the S after it needs half there: the lower bowl fills late at
  # lower gains (S2 96.4 % at gain 4, H 15; 96.6-97.8 at gain 5, H 10; 98.9 at gain 6, H 10)
  boundary: {weight: 1.0, kappa: 10.0, linear: 5.0, margin: 0.2}
  attraction: {gain: 6.0, bandwidth: 0.6, r_occupy: 0.55, grid_spacing: 0.1}
  control_effort: {weight: 0.05}
  velocity: {weight: 5.0, scale: 1.0}   # relative to the moving pattern: settle in its frame
  collision: {potential: cvar, alpha: 0.9, samples: 16, margin: 0.15, kappa_1: 100.0, kappa_2: 2000.0}

prediction:
  # a neighbour re-plans every 0.1 s from where it is, so its new plan strays little from the one it
  # shared: the default roll-forward (acceleration_std 1.0, velocity_std 0.1) grows its CVaR risk so much
  # that 30 drones cannot pack an 18 m^2 pattern (coverage about 0.85 instead of 0.99)
  neighbours: {acceleration_std: 0.1, position_std: 0.02, velocity_std: 0.02}

phases:
  - name: S1
    pattern: S              # 18 m^2, 7.0 m tall; the centre starts on the drones' block
    path: [[8.0, 0.0], [31.0, 0.0]]
    speed: 0.9
    trigger: {type: waypoint}
  - name: Y
    pattern: Y
    path: [[31.0, 0.0], [44.0, 3.0], [57.0, 3.0]]
    speed: 1.0
    trigger: {type: waypoint}
  - name: S2
    pattern: S
    path: [[57.0, 3.0], [70.0, -2.0], [83.0, -2.0]]
    speed: 1.0
    trigger: {type: waypoint}
  - name: U
    pattern: U
    path: [[83.0, -2.0], [96.0, 0.0], [110.0, 0.0]]
    speed: 1.0
    trigger: {type: waypoint}
    # the U's strokes are 1.34 m wide, two rows of drones each: a harder repulsion spreads the rows to the boundary
    # margin, and gain 5 pulls less into the middle between them (the U alone: repulsion 2 / 3 / 3.5 / 4 cover
    # 99.78 / 99.78 / 99.82 / 99.67 %; the whole mission 99.82 %). Only the U's: with repulsion 3 in every phase the
    # S2 covered 96.5 % (results.md)
    planner: {repulsion: {gain: 3.5}, attraction: {gain: 5.0}}

obstacles:
  static:                   # posts along the corridor: one in each phase's track, the others flanking it
    - {centre: [17.5, 0.4], radius: 0.4, name: post_1}
    - {centre: [22.0, 4.6], radius: 0.5, name: post_2}
    - {centre: [26.0, -4.5], radius: 0.4, name: post_3}
    - {centre: [40.0, 2.2], radius: 0.4, name: post_4}
    - {centre: [35.0, -4.0], radius: 0.5, name: post_5}
    - {centre: [48.0, 7.9], radius: 0.4, name: post_6}
    - {centre: [52.0, -1.9], radius: 0.5, name: post_7}
    - {centre: [66.0, -0.2], radius: 0.4, name: post_8}
    - {centre: [61.0, 7.2], radius: 0.4, name: post_9}
    - {centre: [74.0, 2.6], radius: 0.5, name: post_10}
    - {centre: [78.0, -6.5], radius: 0.4, name: post_11}
    - {centre: [91.0, -0.8], radius: 0.4, name: post_12}
    - {centre: [87.0, 3.3], radius: 0.4, name: post_13}
    - {centre: [100.0, -4.5], radius: 0.5, name: post_14}
    - {centre: [104.0, 4.4], radius: 0.4, name: post_15}
