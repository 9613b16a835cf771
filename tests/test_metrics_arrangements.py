"""The metric's reference arrangements (groundstation.metrics.arrangements) and `gs bench coverage`
(its bad flags: tests/test_experiments_bench_cli.py)."""

import json
import sys

import pytest
import torch
from typer.testing import CliRunner

from groundstation.cli.main import app
from groundstation.metrics import cover_radius, coverage, uniformity
from groundstation.metrics.arrangements import coverage_arrangement, lloyd_arrangement
from groundstation.patterns import build_pattern, inside_lattice, pattern_area

AGENTS = 30


def _sized(name: str):
    pattern = build_pattern({"name": name}, agents=AGENTS)
    lattice = inside_lattice(pattern, dtype=torch.float64)
    return pattern, lattice, cover_radius(pattern_area(pattern), AGENTS)


def test_lloyd_puts_every_agent_on_the_centroid_of_its_cell_and_covers_a_disk_as_the_calibration_says():
    pattern, lattice, r = _sized("circle")
    p = lloyd_arrangement(lattice, AGENTS, torch.Generator().manual_seed(0))
    owner = torch.cdist(lattice, p).argmin(dim=1)
    centroids = torch.stack([lattice[owner == i].mean(dim=0) for i in range(AGENTS)])
    assert torch.allclose(p, centroids, atol=1e-5)
    # EVALUATION.md: a centroidal Voronoi arrangement covers 99-100 %, uniformity 0.91-0.95
    assert coverage(p, lattice, r).item() >= 0.99
    assert uniformity(p).item() >= 0.9


def test_lloyd_depends_on_its_seed_only():
    _, lattice, _ = _sized("U")
    a, b, c = (lloyd_arrangement(lattice, AGENTS, torch.Generator().manual_seed(s)) for s in (3, 3, 4))
    assert torch.equal(a, b) and not torch.allclose(a, c)


def test_lloyd_refuses_more_agents_than_lattice_points():
    lattice = torch.zeros((5, 2), dtype=torch.float64)
    with pytest.raises(ValueError, match="1 to 5 agents"):
        lloyd_arrangement(lattice, 6, torch.Generator().manual_seed(0))


def test_optimising_coverage_covers_more_of_a_u_than_lloyd_and_keeps_every_agent_inside():
    pattern, lattice, r = _sized("U")
    lloyd = lloyd_arrangement(lattice, AGENTS, torch.Generator().manual_seed(0))
    optimised = coverage_arrangement(pattern, lattice, r, lloyd, steps=400)
    before, after = coverage(lloyd, lattice, r).item(), coverage(optimised, lattice, r).item()
    assert before < 0.999 < after
    assert bool((pattern.sdf(optimised) < 0).all())


def test_optimising_never_returns_less_coverage_than_its_start():
    pattern, lattice, r = _sized("circle")
    start = lloyd_arrangement(lattice, AGENTS, torch.Generator().manual_seed(1))
    # a step size that throws the agents about: the best arrangement seen is the start itself
    kept = coverage_arrangement(pattern, lattice, r, start, steps=100, lr=5.0)
    assert coverage(kept, lattice, r).item() >= coverage(start, lattice, r).item()


def test_bench_coverage_writes_its_figures(tmp_path, monkeypatch):
    out = tmp_path / "cov"
    args = ["bench", "coverage", "--patterns", "circle,u", "--starts", "2", "--steps", "50", "--out", str(out)]
    monkeypatch.setattr(sys, "argv", ["gs", *args])
    res = CliRunner().invoke(app, args)
    assert res.exit_code == 0, res.output
    data = json.loads((out / "coverage.json").read_text())
    assert data["experiment"] == "coverage" and data["command"] == "gs " + " ".join(args)
    assert [r["pattern"] for r in data["rows"]] == ["circle", "U"]
    for row in data["rows"]:
        assert len(row["lloyd_coverage_per_start"]) == 2
        assert row["lloyd_coverage_min"] <= row["lloyd_coverage_mean"] <= row["lloyd_coverage_max"] <= 1.0
        assert all(o >= l for o, l in zip(row["optimised_coverage_per_start"], row["lloyd_coverage_per_start"]))
    assert "| U | 17.99 |" in (out / "coverage.md").read_text()

