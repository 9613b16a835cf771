"""Motion models the planner can roll out, chosen by name in the planner section (`dynamics.model`)."""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

from groundstation.errors import InputError
from groundstation.planner import typed_mapping
from groundstation.planner.dynamics.base import Dynamics
from groundstation.planner.dynamics.double_integrator import DoubleIntegrator
from groundstation.planner.dynamics.unicycle import Unicycle

# a new model is a new module plus one line here
DYNAMICS_MODELS: dict[str, type[Dynamics]] = {
    "double_integrator": DoubleIntegrator,
    "unicycle": Unicycle,
}


def build_dynamics(data: Any, where: str = "planner.dynamics") -> Dynamics:
    """A model from a mapping like {"model": "double_integrator", "max_speed": 1.5}; InputError names the bad field."""
    if isinstance(data, Dynamics):
        return data
    if not isinstance(data, Mapping):
        raise InputError(f"expected a mapping, found {type(data).__name__}", where=where)
    params = dict(data)
    name = params.pop("model", "double_integrator")
    if name not in DYNAMICS_MODELS:
        raise InputError(f"expected one of {', '.join(DYNAMICS_MODELS)}, found {name!r}", where=f"{where}.model")
    return typed_mapping.load(DYNAMICS_MODELS[name], params, where)


__all__ = ["DYNAMICS_MODELS", "DoubleIntegrator", "Dynamics", "Unicycle", "build_dynamics"]
