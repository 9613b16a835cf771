"""Inside-lattice sampling: alignment, membership, spacing, dtype, area."""

import pytest
import torch

from groundstation.patterns import build_pattern, inside_lattice, lattice_points, pattern_area


def test_lattice_points_are_multiples_of_the_spacing_within_the_bounds():
    pts = lattice_points((-0.12, 0.03, 0.31, 0.26), 0.05)
    idx = pts / 0.05
    torch.testing.assert_close(idx, idx.round(), atol=1e-9, rtol=0)
    assert pts[:, 0].min() == pytest.approx(-0.10) and pts[:, 0].max() == pytest.approx(0.30)
    assert pts[:, 1].min() == pytest.approx(0.05) and pts[:, 1].max() == pytest.approx(0.25)
    assert pts.shape == (9 * 5, 2)


@pytest.mark.parametrize("spacing", [0.05, 0.2])
def test_inside_lattice_is_every_aligned_point_with_negative_sdf(spacing):
    a = build_pattern({"name": "A", "centre": [1.03, -0.4], "rotation": 20}, agents=30)
    inside = inside_lattice(a, spacing, dtype=torch.float64)
    assert (a.sdf(inside) < 0).all()
    torch.testing.assert_close(inside / spacing, (inside / spacing).round(), atol=1e-9, rtol=0)
    # nothing is missed: a wider aligned grid holds no other inside point
    xmin, ymin, xmax, ymax = a.bounds
    wide = lattice_points((xmin - 1, ymin - 1, xmax + 1, ymax + 1), spacing)
    assert int((a.sdf(wide) < 0).sum()) == len(inside)
    assert pattern_area(a, spacing) == pytest.approx(len(inside) * spacing ** 2)


def test_coarser_lattice_is_a_subset_of_the_finer_one_and_dtype_is_honoured():
    c = build_pattern("circle", agents=30)
    fine, coarse = inside_lattice(c, 0.05), inside_lattice(c, 0.1, dtype=torch.float64)
    assert fine.dtype == torch.float32 and coarse.dtype == torch.float64
    fine_keys = {tuple(k) for k in (fine.double() / 0.05).round().long().tolist()}
    assert all((2 * i, 2 * j) in fine_keys for i, j in (coarse / 0.1).round().long().tolist())
    assert len(coarse) == pytest.approx(len(fine) / 4, rel=0.03)


def test_area_of_a_disk_converges_to_pi_r_squared():
    disk = build_pattern({"name": "circle", "size": 6.0})
    assert pattern_area(disk) == pytest.approx(torch.pi * 9, rel=5e-3)
