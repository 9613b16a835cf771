"""Library shapes: names, signs at known points, holes (topology), stroke proportions."""

import numpy as np
import pytest
import torch
from scipy import ndimage

from groundstation.patterns import LIBRARY_NAMES, build_pattern, SIZE_MEANING, canonical_name, lattice_points, library_shape

# (inside points, outside points) in the unit frame (size 1, centred on the origin)
KNOWN_POINTS = {
    "A": ([(0.0, 0.4), (-0.3, -0.35), (0.3, -0.35), (0.0, -0.15)], [(0.0, 0.05), (0.0, -0.4), (-0.4, 0.3), (0.4, 0.3)]),
    "E": ([(-0.22, 0.0), (0.2, 0.4), (0.2, 0.0), (0.2, -0.4)], [(0.1, 0.2), (0.1, -0.2), (0.4, 0.0)]),
    "R": ([(-0.22, -0.3), (0.2, 0.2), (0.2, -0.35), (-0.1, 0.4)], [(-0.05, 0.2), (0.0, -0.35), (0.4, 0.4)]),
    "O": ([(-0.25, 0.0), (0.25, 0.0), (0.0, 0.42), (0.0, -0.42)], [(0.0, 0.0), (0.0, 0.2), (0.4, 0.45)]),
    "S": ([(-0.2, 0.2), (0.0, 0.0), (0.2, -0.2), (0.0, 0.4), (0.0, -0.4)], [(-0.2, -0.12), (0.2, 0.12), (0.0, 0.2)]),
    "Y": ([(0.0, -0.3), (0.0, 0.0), (-0.28, 0.38)], [(0.0, 0.35), (-0.3, -0.3), (0.3, -0.3)]),
    "U": ([(-0.25, 0.3), (0.25, 0.3), (0.0, -0.4)], [(0.0, 0.2), (0.0, -0.1), (0.45, 0.0)]),
    "V": ([(0.0, -0.4), (-0.3, 0.37), (0.3, 0.37)], [(0.0, 0.3), (-0.4, -0.4), (0.4, -0.4)]),
    "8": ([(0.0, 0.4), (0.0, 0.0), (0.0, -0.4), (0.2, 0.2)], [(0.0, 0.2), (0.0, -0.2), (0.3, 0.0), (-0.3, 0.0)]),
    "circle": ([(0.0, 0.0), (0.49, 0.0)], [(0.36, 0.36), (0.51, 0.0)]),
    "square": ([(0.0, 0.0), (0.49, 0.49)], [(0.51, 0.0), (0.0, -0.51)]),
    "star": ([(0.0, 0.0), (0.0, 0.48), (0.0, -0.2)], [(0.0, -0.3), (0.3, 0.3), (0.0, 0.52)]),
    "line": ([(0.0, 0.0), (0.49, 0.04)], [(0.0, 0.06), (0.51, 0.0)]),
    "triangle": ([(0.0, 0.0), (0.0, 0.55), (-0.45, -0.27)], [(0.0, -0.3), (0.3, 0.3), (0.0, 0.6)]),
}

HOLES = {"A": 1, "R": 1, "O": 1, "8": 2, "E": 0, "S": 0, "Y": 0, "U": 0, "V": 0,
         "circle": 0, "square": 0, "star": 0, "line": 0, "triangle": 0}
LETTERS = ["A", "E", "R", "O", "S", "Y", "U", "V", "8"]


def test_library_holds_the_issue_shapes():
    assert set(LIBRARY_NAMES) == set(KNOWN_POINTS) == set(SIZE_MEANING)


def test_names_are_case_insensitive():
    assert canonical_name("a") == "A" and canonical_name("Circle") == "circle" and canonical_name(" STAR ") == "star"
    assert canonical_name("hexagon") is None
    p = torch.rand(50, 2, generator=torch.Generator().manual_seed(0)) - 0.5
    torch.testing.assert_close(library_shape("a").sdf(p), library_shape("A").sdf(p))
    with pytest.raises(KeyError, match="library: A, E"):
        library_shape("hexagon")


@pytest.mark.parametrize("name", LIBRARY_NAMES)
def test_signs_at_known_points(name):
    inside, outside = KNOWN_POINTS[name]
    shape = library_shape(name)
    assert (shape.sdf(torch.tensor(inside)) < 0).all(), shape.sdf(torch.tensor(inside))
    assert (shape.sdf(torch.tensor(outside)) > 0).all(), shape.sdf(torch.tensor(outside))


def _components(shape, spacing=0.05):
    """(pieces of the inside, holes) on a padded lattice: connected components of inside and of outside minus the unbounded one."""
    xmin, ymin, xmax, ymax = shape.bounds
    pts = lattice_points((xmin - 2 * spacing, ymin - 2 * spacing, xmax + 2 * spacing, ymax + 2 * spacing), spacing)
    nx = len(torch.unique(pts[:, 0]))
    inside = (shape.sdf(pts) < 0).reshape(-1, nx).numpy()
    # 4-connectivity: a diagonal gap does not join two regions
    return ndimage.label(inside)[1], ndimage.label(~inside)[1] - 1


@pytest.mark.parametrize("name", LIBRARY_NAMES)
def test_hole_count_and_one_piece(name):
    # the smallest protocol size (15 drones, 9 m^2) on the metrics' 0.05 m lattice
    pieces, holes = _components(build_pattern({"name": name}, agents=15))
    assert holes == HOLES[name]
    assert pieces == 1  # a seam between two parts would split the stroke


@pytest.mark.parametrize("name", LETTERS)
def test_letters_are_strokes_of_width_0_2_height(name):
    shape = library_shape(name)
    xmin, ymin, xmax, ymax = shape.bounds
    assert ymax - ymin == pytest.approx(1.0)  # size is the height
    pts = lattice_points(shape.bounds, 0.0025)
    phi = shape.sdf(pts)
    inside = pts[phi < 0]
    assert inside[:, 1].max() - inside[:, 1].min() == pytest.approx(1.0, abs=0.006)
    # the deepest point of a stroke of width w is w / 2 from its boundary
    assert -phi.min().item() == pytest.approx(0.1, abs=0.003)


def test_star_has_five_points_with_inner_radius_half_the_outer():
    shape = library_shape("star")
    angles = torch.linspace(0, 2 * np.pi, 721, dtype=torch.float64)[:-1]
    rays = torch.stack([torch.cos(angles), torch.sin(angles)], dim=-1)
    # radius of the boundary along each ray, by bisection on the sign
    lo, hi = torch.zeros_like(angles), torch.ones_like(angles)
    for _ in range(30):
        mid = (lo + hi) / 2
        inside = shape.sdf(rays * mid[:, None]) < 0
        lo, hi = torch.where(inside, mid, lo), torch.where(inside, hi, mid)
    radius = lo
    assert radius.max().item() == pytest.approx(0.5, abs=1e-4)
    assert radius.min().item() == pytest.approx(0.25, abs=1e-3)
    tips = ((radius > torch.roll(radius, 1)) & (radius >= torch.roll(radius, -1)) & (radius > 0.49)).sum()
    assert tips == 5
    # the inner vertices lie at radius 0.25, between the tips
    inner = [[0.25 * np.cos(np.pi / 2 + np.pi / 5 * k), 0.25 * np.sin(np.pi / 2 + np.pi / 5 * k)] for k in range(1, 10, 2)]
    torch.testing.assert_close(shape.sdf(torch.tensor(inner, dtype=torch.float64)), torch.zeros(5, dtype=torch.float64))
