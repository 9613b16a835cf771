"""GRF-MPPI planner core: pure tensor code (no I/O, clock or bus), batched over B problems x N agents.

    from groundstation.planner import PlannerConfig, GrfMppi, PlanningContext, Entities
    cfg = PlannerConfig.from_mapping(mission["planner"], where="planner")
    planner = GrfMppi(cfg)
    plan = planner.step(state, context)      # state [B, N, nx] -> plan.control [B, N, nu], plan.trajectory [B, N, H+1, 2]

See docs/planner.md for the shapes, the energy terms and the collision plug-in point.
"""

from groundstation.planner.config import (
    AttractionGains,
    BoundaryGains,
    ControlEffortGains,
    PlannerConfig,
    RepulsionGains,
    VelocityGains,
)
from groundstation.planner.context import Entities, PatternBatch, PlanningContext, pattern_batch
from groundstation.planner.core import GrfMppi, Plan
from groundstation.planner.dynamics import DYNAMICS_MODELS, DoubleIntegrator, Dynamics, build_dynamics
from groundstation.planner.energies import COLLISION_POTENTIALS, UNARY_TERMS
from groundstation.planner.energies.collision_distance import DistanceCollision
from groundstation.planner.neighbours import advance_plans, hold_plans, neighbour_entities, select_neighbours
from groundstation.planner.rollout import Rollout, rollout

__all__ = [
    "AttractionGains",
    "BoundaryGains",
    "COLLISION_POTENTIALS",
    "ControlEffortGains",
    "DYNAMICS_MODELS",
    "DistanceCollision",
    "DoubleIntegrator",
    "Dynamics",
    "Entities",
    "GrfMppi",
    "PatternBatch",
    "Plan",
    "PlannerConfig",
    "PlanningContext",
    "RepulsionGains",
    "Rollout",
    "UNARY_TERMS",
    "VelocityGains",
    "advance_plans",
    "build_dynamics",
    "hold_plans",
    "neighbour_entities",
    "pattern_batch",
    "rollout",
    "select_neighbours",
]
