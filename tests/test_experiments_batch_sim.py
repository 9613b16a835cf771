"""The batch simulator: convergence, removals, collisions and metrics over the living."""

import math

import torch

from groundstation.experiments.batch_sim import Removal, _collided, random_positions, simulate
from groundstation.metrics import cover_radius, coverage, uniformity
from groundstation.patterns import build_pattern, elastic_scale, inside_lattice, pattern_area
from groundstation.planner import PlannerConfig


def small_config(**changes) -> PlannerConfig:
    return PlannerConfig.from_mapping({"samples": 128, "seed": 0, **changes})


def test_a_swarm_of_ten_converges_into_a_circle():
    circle = build_pattern({"name": "circle", "centre": [0, 0]}, agents=10)
    start = random_positions(1, 10, 3.0, 0.5, seed=0)
    result = simulate(small_config(), circle, start, 45)
    assert float(result.coverage[-5:].mean()) > 0.85
    assert int(result.collisions.sum()) == 0 and float(result.min_separation.min()) > 0.4


def test_random_start_is_spread_and_seeded():
    a = random_positions(3, 30, 6.0, 0.5, seed=4)
    assert a.shape == (3, 30, 2) and float(a.abs().max()) <= 6.0
    d = torch.cdist(a, a) + torch.eye(30) * 99
    assert float(d.min()) >= 0.5
    torch.testing.assert_close(random_positions(1, 30, 6.0, 0.5, seed=5)[0], a[1])  # trial b uses seed + b


def test_removal_mid_run_keeps_the_batch_consistent():
    n, steps, at = 12, 12, 6
    pattern = build_pattern({"name": "A", "centre": [0, 0]}, agents=n)
    start = random_positions(2, n, 3.0, 0.5, seed=1)
    r = simulate(small_config(samples=64), pattern, start, steps, removal=Removal(at, (3, 6)))
    assert r.positions.shape == (steps + 1, 2, n, 2) and r.alive.shape == (steps + 1, 2, n)
    assert r.coverage.shape == r.uniformity.shape == r.scale.shape == (steps, 2)
    living = r.alive.sum(-1) + r.collisions.unsqueeze(0)  # collisions would also remove agents
    assert living[: at + 1].tolist() == [[n, n]] * (at + 1)
    assert living[at + 1 :].tolist() == [[n - 3, n - 6]] * (steps - at)
    # the removed vanish: they stay frozen where they were and the metrics ignore them
    gone = r.alive[at] & ~r.alive[at + 1]
    torch.testing.assert_close(r.positions[-1][gone], r.positions[at + 1][gone])
    for b, left in enumerate((n - 3, n - 6)):
        torch.testing.assert_close(r.scale[-1, b], torch.tensor(math.sqrt(left / n)))
        shrunk = elastic_scale(pattern, left, n)
        lattice = inside_lattice(shrunk)
        alive = r.alive[-1, b]
        expected = coverage(r.positions[-1, b][alive], lattice, cover_radius(pattern_area(shrunk), left))
        torch.testing.assert_close(r.coverage[-1, b], expected)
        torch.testing.assert_close(r.uniformity[-1, b], uniformity(r.positions[-1, b][alive]))


def test_collisions_are_centres_closer_than_two_radii():
    pos = torch.tensor([[[0.0, 0.0], [0.39, 0.0], [2.0, 0.0], [2.41, 0.0], [5.0, 0.0]]])
    alive = torch.tensor([[True, True, True, True, False]])
    assert _collided(pos, alive, 0.4).tolist() == [[True, True, False, False, False]]
