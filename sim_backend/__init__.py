"""Stand-ins for the Crazyflies and the motion-capture room.

sim_backend.crazyflie        the virtual Crazyflie firmware
sim_backend.trajectory       its high-level commander's trajectories
sim_backend.world            physics steps, obstacles, crashes
sim_backend.obstacles        static and sinusoidal obstacles
sim_backend.mocap            the motion-capture emitter (noise, latency, dropouts)
sim_backend.mocap_publisher  frames onto the zenoh bus
sim_backend.udp_link         CRTP over UDP, as cflib's udp driver speaks it
sim_backend.realtime         the world in a thread at wall-clock speed
docs/radio_and_sim.md describes all of it.
"""
