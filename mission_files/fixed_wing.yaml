# Fixed-wing generalisation: 8 fixed-wing UAVs (unicycle dynamics: they cannot hover) fly
# seven phases of moving patterns: V formation, V to line, a 12 m channel, straight flight,
# a U-turn, a field of moving obstacles and the return (paper, "Generalization to Fixed-Wing
# UAVs"; EVALUATION.md Experiment 6). The planner is the quadrotors' one: only the robot
# type's vehicle (fixed_wing -> planner.dynamics.model unicycle) and the gains' scale differ.
# Batch bench: gs bench fixedwing (the sim backend flies Crazyflies only, so this file is not
# for gs launch). Reference: docs/moving_and_fixed_wing.md.
name: fixed_wing
description: 8 fixed-wing UAVs fly V, line, a 12 m channel, a U-turn, moving obstacles and the return as moving patterns.

arena:
  bounds: [-20.0, -25.0, 240.0, 75.0]
  floor: 0.0
  ceiling: 120.0

clock: {mode: lockstep, planner_hz: 10, physics_hz: 100}

drivers:
  sim: true
  radio: {driver: mock}
  mocap: {source: sim, rate_hz: 100, noise_std_m: 0.01, dropout: 0.0}

robot_types:
  fixed_wing_uav:
    radius: 0.5             # m: a 1 m wingspan; two aircraft collide closer than 1.0 m
    vehicle: fixed_wing     # the planner rolls out the unicycle model (planner.dynamics)

# 4.0 m ideal spacing: a hexagonal lattice of 4 m pitch has sqrt(3)/2 x 4^2 = 13.86 m^2 per agent
area_per_agent: 13.86

takeoff: {height: 30.0, duration_s: 2.5}

robots:                     # airborne at the start, heading +x at the first phase's speed
  fw1: {uri: radio://0/80/2M/E7E7E7E701, initial_position: [-3.0, -9.0, 30.0], type: fixed_wing_uav}
  fw2: {uri: radio://0/80/2M/E7E7E7E702, initial_position: [-1.5, -3.0, 30.0], type: fixed_wing_uav}
  fw3: {uri: radio://0/80/2M/E7E7E7E703, initial_position: [-1.5, 3.0, 30.0], type: fixed_wing_uav}
  fw4: {uri: radio://0/80/2M/E7E7E7E704, initial_position: [-3.0, 9.0, 30.0], type: fixed_wing_uav}
  fw5: {uri: radio://0/80/2M/E7E7E7E705, initial_position: [3.0, -9.0, 30.0], type: fixed_wing_uav}
  fw6: {uri: radio://0/80/2M/E7E7E7E706, initial_position: [4.5, -3.0, 30.0], type: fixed_wing_uav}
  fw7: {uri: radio://0/80/2M/E7E7E7E707, initial_position: [4.5, 3.0, 30.0], type: fixed_wing_uav}
  fw8: {uri: radio://0/80/2M/E7E7E7E708, initial_position: [3.0, 9.0, 30.0], type: fixed_wing_uav}

planner:
  samples: 256              # K
  horizon: 20               # H: 2 s, about 20 m at cruise
  dt: 0.1                   # = 1 / clock.planner_hz
  temperature: 0.1
  noise_std: [2.0, 0.3]     # Sigma_U^(1/2): m/s^2 on the acceleration, rad/s on the turn rate
  agent_radius: 0.5         # = robot_types.fixed_wing_uav.radius
  sensing_radius: 25.0
  max_neighbours: 7
  energies: [boundary, attraction, control_effort, velocity]
  sdf_grid_spacing: 0.0     # exact Phi (the patterns are tens of metres wide)
  dynamics: {model: unicycle, min_speed: 1.5, max_speed: 14.0, max_accel: 3.0, max_turn_rate: 0.5}
  boundary: {weight: 1.0, kappa: 2.0, linear: 5.0, margin: 0.5}
  attraction: {gain: 1.0, bandwidth: 2.5, r_occupy: 2.8, grid_spacing: 0.5}   # r_occupy = 0.7 x 4 m
  control_effort: {weight: 0.05}
  velocity: {weight: 0.3, scale: 1.0}   # relative to the moving pattern: keep its pace
  collision: {potential: cvar, alpha: 0.9, samples: 16, margin: 2.0, kappa_1: 20.0, kappa_2: 100.0}   # 3.0 m safety distance

phases:
  - name: V formation
    pattern: {name: V, rotation: 90}      # the tip leads (+x)
    path: [[0.0, 0.0], [50.0, 0.0]]
    speed: 9.8
    trigger: {type: waypoint}
  - name: V to line
    pattern: line                         # a column along the track
    path: [[50.0, 0.0], [90.0, 0.0]]
    speed: 9.8
    trigger: {type: waypoint}
  - name: channel
    pattern: line
    path: [[90.0, 0.0], [150.0, 0.0]]     # walls x 95..145, 12 m apart (obstacles.static)
    speed: 9.8
    trigger: {type: waypoint}
  - name: straight
    pattern: {name: V, rotation: 90}
    path: [[150.0, 0.0], [190.0, 0.0]]
    speed: 9.8
    trigger: {type: waypoint}
  - name: U-turn
    pattern: circle                       # 25 m radius at 8.5 m/s: 0.34 rad/s, under the 0.5 rad/s limit
    path: [[190.00, 0.00], [196.47, 0.85], [202.50, 3.35], [207.68, 7.32], [211.65, 12.50], [214.15, 18.53], [215.00, 25.00], [214.15, 31.47], [211.65, 37.50], [207.68, 42.68], [202.50, 46.65], [196.47, 49.15], [190.00, 50.00]]
    speed: 8.5
    trigger: {type: waypoint}
  - name: obstacle field
    pattern: circle
    path: [[190.0, 50.0], [120.0, 50.0]]
    speed: 9.8
    trigger: {type: waypoint}
  - name: return
    pattern: {name: V, rotation: -90}     # the tip leads (-x)
    path: [[120.0, 50.0], [60.0, 50.0]]
    speed: 9.8
    trigger: {type: waypoint}

obstacles:
  static:                   # the channel: two walls of overlapping posts, inner faces at y = +-6 m
    - {centre: [95.0, 7.5], radius: 1.5, name: wall_north_1}
    - {centre: [97.5, 7.5], radius: 1.5, name: wall_north_2}
    - {centre: [100.0, 7.5], radius: 1.5, name: wall_north_3}
    - {centre: [102.5, 7.5], radius: 1.5, name: wall_north_4}
    - {centre: [105.0, 7.5], radius: 1.5, name: wall_north_5}
    - {centre: [107.5, 7.5], radius: 1.5, name: wall_north_6}
    - {centre: [110.0, 7.5], radius: 1.5, name: wall_north_7}
    - {centre: [112.5, 7.5], radius: 1.5, name: wall_north_8}
    - {centre: [115.0, 7.5], radius: 1.5, name: wall_north_9}
    - {centre: [117.5, 7.5], radius: 1.5, name: wall_north_10}
    - {centre: [120.0, 7.5], radius: 1.5, name: wall_north_11}
    - {centre: [122.5, 7.5], radius: 1.5, name: wall_north_12}
    - {centre: [125.0, 7.5], radius: 1.5, name: wall_north_13}
    - {centre: [127.5, 7.5], radius: 1.5, name: wall_north_14}
    - {centre: [130.0, 7.5], radius: 1.5, name: wall_north_15}
    - {centre: [132.5, 7.5], radius: 1.5, name: wall_north_16}
    - {centre: [135.0, 7.5], radius: 1.5, name: wall_north_17}
    - {centre: [137.5, 7.5], radius: 1.5, name: wall_north_18}
    - {centre: [140.0, 7.5], radius: 1.5, name: wall_north_19}
    - {centre: [142.5, 7.5], radius: 1.5, name: wall_north_20}
    - {centre: [145.0, 7.5], radius: 1.5, name: wall_north_21}
    - {centre: [95.0, -7.5], radius: 1.5, name: wall_south_1}
    - {centre: [97.5, -7.5], radius: 1.5, name: wall_south_2}
    - {centre: [100.0, -7.5], radius: 1.5, name: wall_south_3}
    - {centre: [102.5, -7.5], radius: 1.5, name: wall_south_4}
    - {centre: [105.0, -7.5], radius: 1.5, name: wall_south_5}
    - {centre: [107.5, -7.5], radius: 1.5, name: wall_south_6}
    - {centre: [110.0, -7.5], radius: 1.5, name: wall_south_7}
    - {centre: [112.5, -7.5], radius: 1.5, name: wall_south_8}
    - {centre: [115.0, -7.5], radius: 1.5, name: wall_south_9}
    - {centre: [117.5, -7.5], radius: 1.5, name: wall_south_10}
    - {centre: [120.0, -7.5], radius: 1.5, name: wall_south_11}
    - {centre: [122.5, -7.5], radius: 1.5, name: wall_south_12}
    - {centre: [125.0, -7.5], radius: 1.5, name: wall_south_13}
    - {centre: [127.5, -7.5], radius: 1.5, name: wall_south_14}
    - {centre: [130.0, -7.5], radius: 1.5, name: wall_south_15}
    - {centre: [132.5, -7.5], radius: 1.5, name: wall_south_16}
    - {centre: [135.0, -7.5], radius: 1.5, name: wall_south_17}
    - {centre: [137.5, -7.5], radius: 1.5, name: wall_south_18}
    - {centre: [140.0, -7.5], radius: 1.5, name: wall_south_19}
    - {centre: [142.5, -7.5], radius: 1.5, name: wall_south_20}
    - {centre: [145.0, -7.5], radius: 1.5, name: wall_south_21}
  dynamic:                  # the obstacle field: posts crossing the track y = 50 m between x = 190 and 120 m
    - {centre: [178.0, 50.0], radius: 1.0, amplitude: 8.0, direction: [0.0, 1.0], speed: 3.0, phase: 0.0, name: crosser_1}
    - {centre: [166.0, 44.0], radius: 1.0, amplitude: 8.0, direction: [0.0, 1.0], speed: 3.0, phase: 1.6, name: crosser_2}
    - {centre: [154.0, 56.0], radius: 1.0, amplitude: 8.0, direction: [0.0, 1.0], speed: 3.0, phase: 3.1, name: crosser_3}
    - {centre: [142.0, 50.0], radius: 1.0, amplitude: 8.0, direction: [0.0, 1.0], speed: 3.0, phase: 4.7, name: crosser_4}
    - {centre: [172.0, 56.0], radius: 1.0, amplitude: 8.0, direction: [0.0, 1.0], speed: 3.0, phase: 2.2, name: crosser_5}
    - {centre: [148.0, 44.0], radius: 1.0, amplitude: 8.0, direction: [0.0, 1.0], speed: 3.0, phase: 0.8, name: crosser_6}
