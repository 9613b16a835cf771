"""Primitive SDFs are exact signed distances: equal to shapely's, unit gradient, batched, any float dtype."""

import math

import numpy as np
import pytest
import shapely
import shapely.affinity
import torch
from shapely.geometry import LineString, Point, Polygon as ShapelyPolygon

from groundstation.patterns import Arc, Box, Capsule, Circle, Polygon, Ring, library_shape, LIBRARY_NAMES

POLYGONS = {
    "triangle": [(0.0, 0.0), (3.0, 0.2), (1.0, 2.5)],
    "convex hexagon": [(math.cos(a) * 2 + 1, math.sin(a) * 1.5 - 1) for a in np.linspace(0, 2 * math.pi, 7)[:-1]],
    "L (clockwise)": [(0, 0), (0, 3), (1, 3), (1, 1), (2.5, 1), (2.5, 0)],
    "comb": [(0, 0), (4, 0), (4, 3), (3, 3), (3, 1), (2.5, 1), (2.5, 3), (1.5, 3), (1.5, 1), (1, 1), (1, 3), (0, 3)],
    "spiral-ish": [(0, 0), (5, 0), (5, 5), (1, 5), (1, 2), (3, 2), (3, 3), (2, 3), (2, 4), (4, 4), (4, 1), (0, 1)],
}


def _random_points(bounds, n, seed, pad=1.0):
    rng = np.random.default_rng(seed)
    xmin, ymin, xmax, ymax = bounds
    return np.stack([rng.uniform(xmin - pad, xmax + pad, n), rng.uniform(ymin - pad, ymax + pad, n)], axis=1)


def _shapely_sdf(geom, pts):
    dist = shapely.distance(geom.boundary, shapely.points(pts))
    inside = shapely.contains_xy(geom, pts[:, 0], pts[:, 1])
    return np.where(inside, -dist, dist)


@pytest.mark.parametrize("name", list(POLYGONS))
def test_polygon_sdf_equals_shapely_signed_distance(name):
    vertices = POLYGONS[name]
    poly = Polygon(tuple(vertices))
    pts = _random_points(poly.bounds, 3000, seed=len(name))
    ours = poly.sdf(torch.tensor(pts, dtype=torch.float64)).numpy()
    np.testing.assert_allclose(ours, _shapely_sdf(ShapelyPolygon(vertices), pts), atol=1e-4)


def _arc_points(centre, radius, start, sweep, n=4000):
    a = np.linspace(start, start + sweep, n)
    return np.stack([centre[0] + radius * np.cos(a), centre[1] + radius * np.sin(a)], axis=1)


# shapely's curves are polygonal (tolerance about r (1 - cos(pi / (2 quad_segs)))), hence the finer 2e-4 m
CURVED = {
    "circle": (Circle((0.3, -0.2), 1.2), Point(0.3, -0.2).buffer(1.2, quad_segs=512)),
    "box": (Box((1.0, 2.0), (1.5, 0.4)), shapely.box(-0.5, 1.6, 2.5, 2.4)),
    "rotated box": (Box((1.0, 2.0), (1.5, 0.4), angle=0.6),
                    shapely.affinity.rotate(shapely.box(-0.5, 1.6, 2.5, 2.4), 0.6, origin=(1.0, 2.0), use_radians=True)),
    "capsule": (Capsule((-1.0, 0.0), (1.0, 1.5), 0.6), LineString([(-1, 0), (1, 1.5)]).buffer(0.3, quad_segs=512)),
    "ring": (Ring((0.0, 0.0), 1.0, 0.4),
             Point(0, 0).buffer(1.2, quad_segs=512).difference(Point(0, 0).buffer(0.8, quad_segs=512))),
    "flat arc": (Arc((0.5, 0.0), 1.0, 0.4, math.radians(20), math.radians(250)),
                 ShapelyPolygon(np.concatenate([_arc_points((0.5, 0), 1.2, math.radians(20), math.radians(250)),
                                                _arc_points((0.5, 0), 0.8, math.radians(20), math.radians(250))[::-1]]))),
    "round arc": (Arc((0.0, 0.0), 1.0, 0.3, math.radians(-60), math.radians(200), caps="round"),
                  LineString(_arc_points((0, 0), 1.0, math.radians(-60), math.radians(200))).buffer(0.15, quad_segs=512)),
}


@pytest.mark.parametrize("name", list(CURVED))
def test_primitive_sdf_equals_shapely_signed_distance(name):
    shape, geom = CURVED[name]
    pts = _random_points(shape.bounds, 3000, seed=len(name))
    ours = shape.sdf(torch.tensor(pts, dtype=torch.float64)).numpy()
    np.testing.assert_allclose(ours, _shapely_sdf(geom, pts), atol=2e-4)


def _eikonal_check(shape, pts):
    """|grad Phi| at the points where Phi is smooth (autograd agrees with a central difference): these must be 1."""
    p = torch.tensor(pts, dtype=torch.float64, requires_grad=True)
    (grad,) = torch.autograd.grad(shape.sdf(p).sum(), p)
    h = 1e-5
    with torch.no_grad():
        fd = torch.stack([(shape.sdf(p + h * e) - shape.sdf(p - h * e)) / (2 * h)
                          for e in torch.eye(2, dtype=torch.float64)], dim=-1)
    smooth = (fd - grad).norm(dim=-1) < 1e-6
    assert smooth.double().mean() > 0.9, "too few smooth points: the check would be vacuous"
    norm = grad[smooth].norm(dim=-1)
    assert torch.all((norm - 1).abs() < 1e-3), f"|grad Phi| ranges {norm.min():.4f}..{norm.max():.4f}"


@pytest.mark.parametrize("name", list(POLYGONS))
def test_polygon_gradient_has_unit_norm_away_from_the_medial_axis(name):
    vertices = np.array(POLYGONS[name])
    poly = Polygon(tuple(map(tuple, vertices)))
    pts = _random_points(poly.bounds, 2000, seed=7)
    # nearest feature unique: the two nearest edges are either far apart in distance or share the nearest vertex
    edges = [LineString([vertices[i], vertices[(i + 1) % len(vertices)]]) for i in range(len(vertices))]
    d = np.stack([shapely.distance(e, shapely.points(pts)) for e in edges], axis=1)
    d_sorted = np.sort(d, axis=1)
    d_vertex = np.min(np.linalg.norm(pts[:, None, :] - vertices[None], axis=-1), axis=1)
    unique = (d_sorted[:, 1] - d_sorted[:, 0] > 1e-2) | (np.abs(d_vertex - d_sorted[:, 0]) < 1e-12)
    p = torch.tensor(pts[unique], dtype=torch.float64, requires_grad=True)
    (grad,) = torch.autograd.grad(poly.sdf(p).sum(), p)
    assert len(p) > 1000
    torch.testing.assert_close(grad.norm(dim=-1), torch.ones(len(p), dtype=torch.float64), atol=1e-3, rtol=0)


@pytest.mark.parametrize("name", list(CURVED) + [f"library {n}" for n in LIBRARY_NAMES])
def test_gradient_has_unit_norm_where_smooth(name):
    shape = CURVED[name][0] if name in CURVED else library_shape(name.removeprefix("library "))
    _eikonal_check(shape, _random_points(shape.bounds, 2000, seed=3, pad=0.3))


def test_gradient_is_finite_at_centres_corners_and_on_the_boundary():
    shapes = [Circle((0.0, 0.0), 1.0), Box((0.0, 0.0), (1.0, 1.0)), Ring((0.0, 0.0), 1.0, 0.2),
              Capsule((0.0, 0.0), (1.0, 0.0), 0.2), Polygon(((0.0, 0.0), (1.0, 0.0), (0.0, 1.0)))]
    pts = torch.tensor([[0.0, 0.0], [1.0, 1.0], [1.0, 0.0], [0.0, 1.0], [0.5, 0.0]], requires_grad=True)
    for shape in shapes:
        (grad,) = torch.autograd.grad(shape.sdf(pts).sum(), pts)
        assert torch.isfinite(grad).all(), type(shape).__name__


@pytest.mark.parametrize("dtype", [torch.float32, torch.float64])
def test_sdf_is_batched_over_leading_dims_and_keeps_dtype(dtype):
    shape = library_shape("A")
    p = torch.randn(3, 4, 5, 2, dtype=dtype, generator=torch.Generator().manual_seed(0))
    phi = shape.sdf(p)
    assert phi.shape == (3, 4, 5) and phi.dtype == dtype
    flat = torch.stack([shape.sdf(q) for q in p.reshape(-1, 2)])
    torch.testing.assert_close(phi.reshape(-1), flat)


def test_float32_agrees_with_float64():
    shape = library_shape("8").scaled(5.0).translated((1.0, -2.0))
    p = torch.tensor(_random_points(shape.bounds, 1000, seed=1), dtype=torch.float64)
    torch.testing.assert_close(shape.sdf(p.float()).double(), shape.sdf(p), atol=1e-5, rtol=0)


def test_scaling_translation_rotation_follow_their_definitions():
    base = Polygon(((0.0, 0.0), (2.0, 0.0), (0.5, 1.0)))
    p = torch.tensor(_random_points(base.bounds, 500, seed=2, pad=3.0), dtype=torch.float64)
    s, c, theta = 1.7, torch.tensor([0.4, -1.1], dtype=torch.float64), 0.8
    torch.testing.assert_close(base.scaled(s).sdf(p), s * base.sdf(p / s))  # Phi_s(p) = s Phi(p / s)
    torch.testing.assert_close(base.translated(c.tolist()).sdf(p), base.sdf(p - c))
    rot = torch.tensor([[math.cos(theta), -math.sin(theta)], [math.sin(theta), math.cos(theta)]], dtype=torch.float64)
    torch.testing.assert_close(base.rotated(theta).sdf(p), base.sdf(p @ rot))  # p @ R = R^T p
    # rotation acts about the pattern's own origin, before its translation: the centre stays put
    assert Circle((0.0, 0.0), 1.0).translated((5.0, 0.0)).rotated(1.0).centre == pytest.approx((5.0, 0.0))
    moved = base.translated((5.0, 0.0))
    torch.testing.assert_close(moved.rotated(theta).sdf(p), base.sdf((p - torch.tensor([5.0, 0.0], dtype=torch.float64)) @ rot))
