"""The runtime's pure logic, tested without the bus (docs/runtime.md).

- `formation`: the pattern each group forms at a time (sizing, elastic scale, moving centre) and its metrics.
- `transitions`: when a phase ends (converged / timeout / waypoint / operator, and the safety cap).
- `dispatch`: which worker plans which drone; what to do when a worker dies.
- `worker_core`: bus state -> planner inputs -> Plan and Setpoint payloads.
- `summary`: the run summary JSON (docs/cli.md).
- `clock_estimate`: now on the clock that stamps frames, states and tracks (wall-clock mode).
"""
