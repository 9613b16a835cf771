# Real Crazyflies: demo.yaml's two phases with the sim switched off. Template for a lab; read
# docs/real_crazyflies.md first (radio addresses, the mocap bridge, the safety checklist).
#   gs validate mission_files/hardware_demo.yaml
#   gs launch mission_files/hardware_demo.yaml      # no sim: radio, tracker, workers, sequencer
name: hardware_demo
description: 6 real Crazyflies form a circle, then a square (motion capture through a bridge on mocap/frame).

arena:                      # the room's flyable volume, centred on the mocap origin
  size: [4.0, 4.0]
  ceiling: 2.0

clock: {mode: realtime, planner_hz: 10, physics_hz: 480}   # real drones fly in wall-clock time

drivers:
  sim: false
  radio:
    driver: cflib           # pip install -e ".[radio]"; one Crazyradio, ids as in the URIs below
    radios:
      - {id: 0, channel: 80, datarate: 2M}
  mocap:
    source: external        # a bridge publishes mocap/frame (drivers/mocap_frame.py) with bodies cf1..cf6
    rate_hz: 120

area_per_agent: 0.35

takeoff: {height: 1.0, duration_s: 2.0}

robots:                     # set the addresses with cfclient; initial positions are where the drones stand
  cf1: {uri: radio://0/80/2M/E7E7E7E701, initial_position: [1.200, 0.000, 0.0]}
  cf2: {uri: radio://0/80/2M/E7E7E7E702, initial_position: [0.600, 1.039, 0.0]}
  cf3: {uri: radio://0/80/2M/E7E7E7E703, initial_position: [-0.600, 1.039, 0.0]}
  cf4: {uri: radio://0/80/2M/E7E7E7E704, initial_position: [-1.200, 0.000, 0.0]}
  cf5: {uri: radio://0/80/2M/E7E7E7E705, initial_position: [-0.600, -1.039, 0.0]}
  cf6: {uri: radio://0/80/2M/E7E7E7E706, initial_position: [0.600, -1.039, 0.0]}

planner:
  samples: 512
  horizon: 15
  dt: 0.1
  dynamics: {model: double_integrator, max_speed: 0.8, max_accel: 1.5}   # gentler than the sim missions

phases:
  - name: circle
    pattern: circle
    trigger: {type: converged, coverage: 0.9, hold_s: 1.0}
    timeout_s: 30
  - name: square
    pattern: square
    trigger: {type: converged, coverage: 0.9, hold_s: 1.0}
    timeout_s: 30
