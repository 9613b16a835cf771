"""The sim process's pure parts: the world a mission describes, and the lockstep barrier (no bus here).

world_builder  mission -> sim_backend World (virtual Crazyflies, obstacles) and the mocap emitter's settings
lockstep       TickBarrier: who must answer tick k before the sim steps on (docs/runtime.md "Lockstep")
"""

from groundstation.simulation.lockstep import Missing, TickBarrier
from groundstation.simulation.world_builder import build_world, mocap_config, tick_steps

__all__ = ["Missing", "TickBarrier", "build_world", "mocap_config", "tick_steps"]
