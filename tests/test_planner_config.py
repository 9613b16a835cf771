"""PlannerConfig: typed settings from a mission's planner section, errors naming the field."""

import pytest

from groundstation.errors import InputError
from groundstation.planner import DistanceCollision, DoubleIntegrator, PlannerConfig


def test_defaults_and_overrides_load():
    cfg = PlannerConfig.from_mapping(
        {"samples": 64, "attraction": {"gain": 3}, "dynamics": {"model": "double_integrator", "max_speed": 2.0}}
    )
    assert cfg.samples == 64
    assert cfg.attraction.gain == 3.0 and isinstance(cfg.attraction.gain, float)
    assert cfg.attraction.bandwidth == PlannerConfig().attraction.bandwidth  # untouched keys keep defaults
    assert cfg.dynamics == DoubleIntegrator(max_speed=2.0)
    assert isinstance(cfg.collision, DistanceCollision)


def test_round_trip_through_plain_data():
    cfg = PlannerConfig.from_mapping({"temperature": 0.2, "energies": ["boundary", "repulsion"], "collision": "none"})
    assert cfg.collision is None
    assert PlannerConfig.from_mapping(cfg.to_mapping()) == cfg


@pytest.mark.parametrize(
    ("data", "where", "says"),
    [
        ({"sample": 10}, "planner.sample", "unknown setting"),
        ({"samples": "many"}, "planner.samples", "expected an integer"),
        ({"samples": True}, "planner.samples", "expected an integer"),
        ({"samples": 0}, "planner.samples", "from 1 to 65536"),
        ({"temperature": -1.0}, "planner.temperature", "positive"),
        ({"attraction": {"bandwidth": 0}}, "planner.attraction.bandwidth", "positive"),
        ({"attraction": {"radius": 1}}, "planner.attraction.radius", "unknown setting"),
        ({"attraction": {"method": "fast"}}, "planner.attraction.method", "expected one of field, exact"),
        ({"boundary": 3}, "planner.boundary", "expected a mapping"),
        ({"energies": ["boundary", "gravity"]}, "planner.energies", "gravity"),
        ({"noise_std": [1.0]}, "planner.noise_std", "expected 2 values"),
        ({"noise_std": [1.0, "x"]}, "planner.noise_std[1]", "finite number"),
        ({"collision": {"potential": "magic"}}, "planner.collision.potential", "magic"),
        ({"collision": {"gain": -2}}, "planner.collision.gain", ">= 0"),
        ({"dynamics": {"model": "helicopter"}}, "planner.dynamics.model", "helicopter"),
        ({"dynamics": {"max_speed": 0}}, "planner.dynamics.max_speed", "positive"),
        ({"device": "gpu7"}, "planner.device", "torch device"),
        ({"dtype": "float16"}, "planner.dtype", "float32, float64"),
    ],
)
def test_bad_fields_are_named(data, where, says):
    with pytest.raises(InputError) as err:
        PlannerConfig.from_mapping(data, where="planner")
    assert err.value.where == where
    assert says in str(err.value)


def test_direct_construction_checks_too():
    with pytest.raises(InputError) as err:
        PlannerConfig(horizon=0)
    assert err.value.where == "horizon"


def test_a_phase_changes_the_gains_it_names_field_by_field_and_nothing_else():
    base = PlannerConfig.from_mapping({"samples": 64, "repulsion": {"gain": 2.0, "bandwidth": 0.7}})
    first, second = base.for_phases([{}, {"repulsion": {"gain": 3}, "boundary": {"margin": 0.2}}])
    assert first == base
    assert second.repulsion.gain == 3.0 and second.repulsion.bandwidth == 0.7  # the mission's bandwidth kept
    assert second.boundary.margin == 0.2 and second.boundary.weight == base.boundary.weight
    assert second.with_(repulsion=base.repulsion, boundary=base.boundary) == base


@pytest.mark.parametrize(
    ("gains", "where", "says"),
    [
        ({"horizon": 10}, "phases[1].planner.horizon", "expected one of boundary, attraction, repulsion"),
        ({"collision": {"margin": 0.1}}, "phases[1].planner.collision", "energy gains"),
        ({"repulsion": 3}, "phases[1].planner.repulsion", "expected a mapping"),
        ({"repulsion": {"gain": -1}}, "phases[1].planner.repulsion.gain", ">= 0"),
        ({"attraction": {"radius": 1}}, "phases[1].planner.attraction.radius", "unknown setting"),
        ("fast", "phases[1].planner", "expected a mapping"),
    ],
)
def test_a_bad_phase_gain_is_named_by_phase_and_field(gains, where, says):
    with pytest.raises(InputError) as err:
        PlannerConfig().for_phases([{}, gains])
    assert err.value.where == where
    assert says in str(err.value)
