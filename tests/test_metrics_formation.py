"""Formation metrics on constructed configurations with known answers (EVALUATION.md, Metrics)."""

import math

import pytest
import torch

from groundstation.metrics import (composite, convergence_step, cover_radius, coverage, formation_metrics,
                                   min_separation, nearest_neighbour_distance, pattern_score, uniformity)
from groundstation.patterns import build_pattern, inside_lattice, pattern_area

DISK = build_pattern("circle", agents=100)


def _hex_lattice_in(pattern, agents, dtype=torch.float64):
    d = math.sqrt(2 * pattern_area(pattern) / (math.sqrt(3) * agents))
    j, i = torch.meshgrid(torch.arange(-30, 31), torch.arange(-30, 31), indexing="ij")
    pts = torch.stack([(i + 0.5 * (j % 2)) * d, j * d * math.sqrt(3) / 2], dim=-1).reshape(-1, 2).to(dtype)
    return pts[pattern.sdf(pts) < 0]


def _uniform_in(pattern, n, generator, dtype=torch.float64):
    xmin, ymin, xmax, ymax = pattern.bounds
    out = torch.empty(0, 2, dtype=dtype)
    while len(out) < n:
        cand = torch.rand(4 * n, 2, generator=generator, dtype=dtype) * torch.tensor([xmax - xmin, ymax - ymin], dtype=dtype) \
            + torch.tensor([xmin, ymin], dtype=dtype)
        out = torch.cat([out, cand[pattern.sdf(cand) < 0]])
    return out[:n]


def test_cover_radius_matches_the_worked_example():
    assert cover_radius(18.0, 30) == pytest.approx(0.7 * 0.8324, rel=1e-3)  # d_hex = 0.83 m, r_cover = 0.58 m


def test_hexagonal_lattice_filling_a_disk_covers_and_is_uniform():
    hexa = _hex_lattice_in(DISK, 100)
    assert 90 <= len(hexa) <= 110
    m = formation_metrics(hexa, DISK)
    assert m["coverage"] > 0.97
    assert m["uniformity"] > 0.95
    assert m["pattern_score"] == 1.0
    assert m["r_cover"].item() == pytest.approx(cover_radius(pattern_area(DISK), len(hexa)))


def test_uniform_random_points_cover_about_82_percent():
    g = torch.Generator().manual_seed(0)
    configs = torch.stack([_uniform_in(DISK, 100, g) for _ in range(20)])  # [20, 100, 2]
    m = formation_metrics(configs, DISK)
    assert m["coverage"].shape == (20,)
    assert m["coverage"].mean().item() == pytest.approx(0.82, abs=0.03)
    assert 0.45 < m["uniformity"].mean().item() < 0.75  # EVALUATION.md calibration: random 0.52-0.67


def test_agents_all_outside_score_zero():
    outside = _hex_lattice_in(DISK, 100) + torch.tensor([50.0, 0.0], dtype=torch.float64)
    m = formation_metrics(outside, DISK)
    assert m["pattern_score"] == 0.0 and m["coverage"] == 0.0
    assert m["composite"].item() == pytest.approx(0.3 * m["uniformity"].item())


def test_pattern_score_counts_living_agents_inside():
    p = torch.tensor([[0.0, 0.0], [1.0, 0.0], [100.0, 0.0], [200.0, 0.0]])
    assert pattern_score(p, DISK).item() == pytest.approx(0.5)
    assert pattern_score(p, DISK, torch.tensor([True, True, False, True])).item() == pytest.approx(2 / 3)


def test_uniformity_of_known_spacings():
    equal = torch.tensor([[0.0, 0.0], [1.0, 0.0], [2.0, 0.0], [3.0, 0.0]])
    assert uniformity(equal).item() == pytest.approx(1.0)
    # nn distances 1, 1, 3, 3 -> mean 2, population std 1, CV 0.5
    uneven = torch.tensor([[0.0, 0.0], [1.0, 0.0], [4.0, 0.0], [7.0, 0.0], [8.0, 0.0]])
    nn = nearest_neighbour_distance(uneven, torch.tensor([True, True, False, True, True]))
    assert nn.tolist() == [1.0, 1.0, math.inf, 1.0, 1.0]
    five = torch.tensor([[0.0, 0.0], [1.0, 0.0], [4.0, 0.0], [5.0, 0.0], [20.0, 0.0], [23.0, 0.0]])
    # nn: 1, 1, 1, 1, 3, 3 -> mean 5/3, std sqrt(8/9), CV 0.5657
    assert uniformity(five).item() == pytest.approx(1 / (1 + math.sqrt(8 / 9) / (5 / 3)), rel=1e-6)
    assert math.isnan(uniformity(equal, torch.tensor([True, False, False, False])).item())


def test_coverage_ignores_dead_agents_and_accepts_batched_lattices_and_radii():
    lattice = torch.tensor([[0.0, 0.0], [1.0, 0.0], [2.0, 0.0], [3.0, 0.0]])
    agents = torch.tensor([[0.0, 0.1], [3.0, 0.0]])
    assert coverage(agents, lattice, 0.5).item() == pytest.approx(0.5)
    assert coverage(agents, lattice, 0.5, alive=torch.tensor([False, True])).item() == pytest.approx(0.25)
    assert coverage(agents, lattice, torch.tensor([0.05, 1.5])).tolist() == pytest.approx([0.25, 1.0])
    batched = coverage(agents, torch.stack([lattice, lattice + 10]), 0.5)
    assert batched.tolist() == pytest.approx([0.5, 0.0])
    masked = coverage(agents, lattice, 0.5, lattice_mask=torch.tensor([True, False, False, True]))
    assert masked.item() == pytest.approx(1.0)


def test_coverage_chunks_a_large_lattice_identically():
    g = torch.Generator().manual_seed(1)
    big = torch.rand(50_000, 2, generator=g) * 50
    agents = torch.rand(20, 30, 2, generator=g) * 50  # 20 x 30 x 50k distances: several chunks
    whole = coverage(agents, big, 1.0)
    per_trial = torch.stack([coverage(a, big, 1.0) for a in agents])
    torch.testing.assert_close(whole, per_trial)


@pytest.mark.parametrize("dtype", [torch.float32, torch.float64])
def test_batched_results_equal_per_trial_results(dtype):
    g = torch.Generator().manual_seed(2)
    a = build_pattern({"name": "A", "centre": [1, 1]}, agents=30)
    trials = torch.stack([_uniform_in(a, 30, g, dtype) for _ in range(4)]).reshape(2, 2, 30, 2)
    trials[0, 1, :3] += 20.0  # some agents outside
    alive = torch.rand(2, 2, 30, generator=g) > 0.2
    batched = formation_metrics(trials, a, alive)
    for key in ("pattern_score", "uniformity", "coverage", "composite", "min_separation", "r_cover"):
        assert batched[key].shape == (2, 2) and batched[key].dtype == dtype
        for i in range(2):
            for j in range(2):
                single = formation_metrics(trials[i, j], a, alive[i, j])[key]
                torch.testing.assert_close(batched[key][i, j], single, msg=key)


def test_float32_and_float64_agree():
    g = torch.Generator().manual_seed(3)
    x = torch.stack([_uniform_in(DISK, 100, g) for _ in range(3)])
    m64, m32 = formation_metrics(x, DISK), formation_metrics(x.float(), DISK)
    for key in ("pattern_score", "uniformity", "coverage", "min_separation"):
        torch.testing.assert_close(m32[key].double(), m64[key], atol=2e-3, rtol=0, msg=key)


def test_composite_weights():
    assert composite(torch.tensor(1.0), torch.tensor(0.5), torch.tensor(0.25)).item() == pytest.approx(0.4 + 0.15 + 0.075)


def test_convergence_step_is_first_reach_of_95_percent_of_final():
    series = torch.tensor([0.0, 0.3, 0.6, 0.93, 0.97, 0.99, 1.0, 1.0, 1.0, 1.0, 1.0])
    # final = mean of the last 5 = 1.0; first step >= 0.95 is index 4
    assert convergence_step(series).item() == 4
    batched = torch.stack([series, torch.linspace(0, 1, 11), torch.ones(11)])
    # linspace: final = mean(0.6..1.0) = 0.8, 95% = 0.76 -> first index 8
    assert convergence_step(batched).tolist() == [4, 8, 0]


def test_min_separation_of_living_agents():
    p = torch.tensor([[[0.0, 0.0], [0.3, 0.4], [5.0, 0.0]], [[0.0, 0.0], [2.0, 0.0], [2.0, 1.0]]])
    assert min_separation(p).tolist() == pytest.approx([0.5, 1.0])
    assert min_separation(p, torch.tensor([[False, True, True], [True, True, True]])).tolist() == \
        pytest.approx([math.hypot(4.7, 0.4), 1.0])
    assert min_separation(p[:, :1]).tolist() == [math.inf, math.inf]


def test_metrics_keep_the_lattice_consistent_with_the_area():
    m = formation_metrics(_hex_lattice_in(DISK, 100), DISK)
    assert m["area_m2"] == pytest.approx(len(inside_lattice(DISK)) * 0.05 ** 2)
    assert m["area_m2"] == pytest.approx(60.0, rel=0.02)
