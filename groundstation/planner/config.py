"""PlannerConfig: every weight, radius and gain of GRF-MPPI in one typed object.

Load it from a mission file's planner section with
`PlannerConfig.from_mapping(mission["planner"], where="planner")`; any unknown
key, wrong type or bad value raises groundstation.errors.InputError naming the
field (e.g. `planner.attraction.bandwidth: expected a positive number, found 0`).
Units: metres, seconds, radians; energies are dimensionless (their scale is set
against the temperature lambda).
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass, fields, is_dataclass, replace
from typing import Any, Literal

import torch

from groundstation.errors import InputError
from groundstation.planner import typed_mapping
from groundstation.planner.dynamics import DYNAMICS_MODELS, DoubleIntegrator, Dynamics, build_dynamics
from groundstation.planner.energies import COLLISION_POTENTIALS, UNARY_TERMS, CollisionSettings, build_collision
from groundstation.planner.energies.collision_distance import DistanceCollision
from groundstation.limits import MAX_HORIZON, MAX_SAMPLES
from groundstation.planner.typed_mapping import (
    all_positive,
    check_settings,
    each_one_of,
    non_negative,
    positive,
    positive_at_most,
    setting,
)


@dataclass(frozen=True)
class BoundaryGains:
    """Boundary potential psi_b = kappa_b phi_b^2 + lambda_b phi_b, phi_b = max(0, Phi + eps) (eq:psi_boundary),
    entering the unary pattern potential as w_b psi_b (eq:psi_form_unary)."""

    weight: float = setting(1.0, "w_b: weight of the boundary potential against the density potential (eq:psi_form_unary)", non_negative)
    kappa: float = setting(10.0, "kappa_b: quadratic penalty weight (per m^2)", non_negative)
    linear: float = setting(5.0, "lambda_b: linear penalty weight (per m)", non_negative)
    margin: float = setting(0.1, "eps: soft margin (m); the penalty starts eps inside the boundary", non_negative)

    def __post_init__(self) -> None:
        check_settings(self)


@dataclass(frozen=True)
class AttractionGains:
    """Unoccupied-region attraction psi_attract = gamma_a |a_i| (eq:psi_attract), a_i the Gaussian mean shift
    towards unoccupied inside grid points (eq:attraction)."""

    gain: float = setting(2.0, "gamma_a: weight of |a_i| (per m)", non_negative)
    bandwidth: float = setting(0.6, "h: Gaussian kernel bandwidth K(u) = exp(-u^2/2), u = |p - g| / h (m)", positive)
    r_occupy: float = setting(0.6, "r_occupy: a grid point closer than this to any agent is occupied (m)", positive)
    grid_spacing: float = setting(0.1, "spacing of the candidate grid points g_k inside the pattern (m)", positive)
    method: Literal["field", "exact"] = setting(
        "field",
        "field: S0, S1 precomputed once per cycle on the grid and bilinearly interpolated; "
        "exact: the sums of eq:attraction over every unoccupied point at every rollout state",
    )

    def __post_init__(self) -> None:
        check_settings(self)


@dataclass(frozen=True)
class RepulsionGains:
    """Neighbour repulsion psi_repul = -gamma_r |m_i| (eq:psi_meanshift), m_i the Gaussian mean shift
    towards the neighbours (eq:ms_neighbor)."""

    gain: float = setting(2.0, "gamma_r: weight of |m_i| (per m)", non_negative)
    bandwidth: float = setting(0.6, "h: Gaussian kernel bandwidth (m)", positive)

    def __post_init__(self) -> None:
        check_settings(self)


@dataclass(frozen=True)
class ControlEffortGains:
    """Control effort u^T R u (eq:stochasticOC_generic) with R = weight diag(1 / control_scale^2)."""

    weight: float = setting(0.05, "weight of sum_c (u_c / scale_c)^2 per step (dimensionless)", non_negative)

    def __post_init__(self) -> None:
        check_settings(self)


@dataclass(frozen=True)
class VelocityGains:
    """Hover preference w |v / v_scale|^2 per step (a unary smoothness potential)."""

    weight: float = setting(0.0, "weight of the squared speed (dimensionless)", non_negative)
    scale: float = setting(1.0, "v_scale: the speed that costs `weight` (m/s)", positive)

    def __post_init__(self) -> None:
        check_settings(self)


# the energy terms' gains: read by the energies at every cycle, so they may change from one cycle to the next (a
# mission phase's `planner`); every other setting shapes the planner's tensors or its sampler and is fixed for a run
PHASE_GAINS = ("boundary", "attraction", "repulsion", "control_effort", "velocity")


def _plain(value: Any) -> Any:
    if is_dataclass(value) and not isinstance(value, type):
        return {f.name: _plain(getattr(value, f.name)) for f in fields(value)}
    if isinstance(value, tuple):
        return [_plain(v) for v in value]
    return value


def _model_name(dynamics: Dynamics) -> str:
    return next(name for name, cls in DYNAMICS_MODELS.items() if isinstance(dynamics, cls))


def _device(value: Any) -> str | None:
    try:
        torch.device(value)
    except (RuntimeError, TypeError):
        return f"expected a torch device such as 'cpu' or 'cuda:0', found {value!r}"
    return None


@dataclass(frozen=True)
class PlannerConfig:
    """GRF-MPPI settings (paper Algorithm 1). Nested sections hold the gains of each energy term.

    The local Gibbs energy of agent i at a rollout state is the sum of the unary
    terms named in `energies` and of the pairwise collision potential named by
    `collision.potential` (eq:local_gibbs_energy); a trajectory's energy S sums it
    over steps 1..H (eq:trajectory_energy, the fixed initial state adds a constant).
    """

    samples: int = setting(1024, "K: control sequences sampled per agent and cycle", positive_at_most(MAX_SAMPLES))
    horizon: int = setting(15, "H (the paper's T): steps per rollout", positive_at_most(MAX_HORIZON))
    dt: float = setting(0.1, "rollout time step (s)", positive)
    temperature: float = setting(0.05, "lambda: MPPI temperature, weights softmax(-(S - min S) / lambda) (eq:monte_carlo)", positive)
    noise_std: tuple[float, ...] = setting(
        (1.5, 1.5), "diagonal of Sigma_U^(1/2): std of the control perturbation per channel (control units, eq:control_param)", all_positive
    )
    energies: tuple[str, ...] = setting(
        ("boundary", "attraction", "control_effort"),
        "unary terms summed into H_i, by name (boundary, attraction, repulsion, control_effort, velocity)",
        each_one_of(lambda: UNARY_TERMS),
    )
    sdf_grid_spacing: float = setting(
        0.05, "Phi is sampled once per pattern on a grid of this spacing (m) and interpolated; 0: exact Phi at every state", non_negative
    )
    sensing_radius: float = setting(3.0, "agents closer than this are neighbours (m)", positive)
    max_neighbours: int = setting(8, "at most this many nearest neighbours enter the pairwise terms", positive)
    agent_radius: float = setting(0.2, "body radius of a planned agent (m); a collision is a centre distance < 2 radii", positive)
    seed: int = setting(0, "seed of the sampler's torch.Generator (same seed, same run)", non_negative)
    device: str = setting("cpu", "torch device of every planner tensor", _device)
    dtype: Literal["float32", "float64"] = setting("float32", "floating point type of every planner tensor")
    dynamics: Dynamics = setting(DoubleIntegrator(), "motion model rolled out (dynamics.model names it)", load=build_dynamics)
    boundary: BoundaryGains = setting(BoundaryGains(), "boundary potential (eq:psi_boundary)")
    attraction: AttractionGains = setting(AttractionGains(), "unoccupied-region attraction (eq:attraction, eq:psi_attract)")
    repulsion: RepulsionGains = setting(RepulsionGains(), "neighbour repulsion (eq:ms_neighbor, eq:psi_meanshift)")
    control_effort: ControlEffortGains = setting(ControlEffortGains(), "control effort (eq:stochasticOC_generic)")
    velocity: VelocityGains = setting(VelocityGains(), "hover preference (speed cost)")
    collision: CollisionSettings | None = setting(
        DistanceCollision(),
        "pairwise collision potential and its gains (eq:psi_obstacle); `potential` names it, none (None) disables it",
        load=build_collision,
    )

    def __post_init__(self) -> None:
        check_settings(self)
        if len(self.noise_std) != self.dynamics.control_dim:
            raise InputError(
                f"expected {self.dynamics.control_dim} values (one per control of {type(self.dynamics).__name__}), found {len(self.noise_std)}",
                where="noise_std",
            )

    @classmethod
    def from_mapping(cls, data: Mapping[str, Any] | None, where: str = "planner") -> PlannerConfig:
        """Settings from a mission file's planner section; missing keys keep the defaults.

        `collision: none` (or {"potential": "none"}) disables the pairwise collision term.
        Raises InputError(where="planner.<field>") on unknown keys, wrong types or bad values.
        """
        try:
            return typed_mapping.load(cls, {} if data is None else data, where)
        except InputError as exc:
            if exc.where and not exc.where.startswith(where):
                # a cross-field check in __post_init__ names the field without the section
                raise InputError(str(exc).split(": ", 1)[1], where=f"{where}.{exc.where}") from None
            raise

    def to_mapping(self) -> dict[str, Any]:
        """The settings as plain data that from_mapping reads back (for results files and missions)."""
        data = _plain(self)
        data["dynamics"] = {"model": _model_name(self.dynamics), **data["dynamics"]}
        data["collision"] = "none" if self.collision is None else data["collision"]
        return data

    def with_(self, **changes: Any) -> PlannerConfig:
        """A copy with some fields replaced (e.g. `cfg.with_(samples=64)`)."""
        return replace(self, **changes)

    def with_gains(self, gains: Mapping[str, Any], where: str = "gains") -> PlannerConfig:
        """A copy with some energy terms' gains changed: each section of `gains` (one of PHASE_GAINS) is merged
        field by field over this config's, e.g. {"repulsion": {"gain": 3.0}}. InputError names a bad field."""
        if not isinstance(gains, Mapping):
            raise InputError(f"expected a mapping, found {type(gains).__name__}", where=where)
        changes = {}
        for name, section in gains.items():
            if name not in PHASE_GAINS:
                raise InputError(f"expected one of {', '.join(PHASE_GAINS)} (the energy gains that can change from "
                                 f"one cycle to the next), found {name!r}", where=f"{where}.{name}")
            if not isinstance(section, Mapping):
                raise InputError(f"expected a mapping, found {type(section).__name__}", where=f"{where}.{name}")
            current = getattr(self, name)
            changes[name] = typed_mapping.load(type(current), {**_plain(current), **section}, f"{where}.{name}")
        return replace(self, **changes)

    def for_phases(self, phase_gains: Sequence[Mapping[str, Any]]) -> tuple[PlannerConfig, ...]:
        """The config of each mission phase: this one with the phase's `planner` gains (with_gains)."""
        return tuple(self.with_gains(g, where=f"phases[{i}].planner") for i, g in enumerate(phase_gains))

    @property
    def torch_dtype(self) -> torch.dtype:
        return torch.float32 if self.dtype == "float32" else torch.float64


__all__ = [
    "AttractionGains",
    "BoundaryGains",
    "COLLISION_POTENTIALS",
    "ControlEffortGains",
    "PHASE_GAINS",
    "PlannerConfig",
    "RepulsionGains",
    "VelocityGains",
]
