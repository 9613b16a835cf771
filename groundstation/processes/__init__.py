"""Runtime processes: thin shells around pure cores (docs/runtime.md).

common      argument types, logging, signals, the bus session and the process's liveliness token
sim         `gs sim`: sim_backend world, mocap, the mock radio's air, the lockstep clock
radio       `gs radio`: setpoints and commands -> CRTP packets -> radio driver (mock or cflib)
tracker     `gs tracker`: mocap frames -> drone states and obstacle tracks
"""
