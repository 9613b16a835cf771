"""build_pattern: the description format, sizing, composition and its error messages."""

import math

import pytest
import torch

from groundstation.errors import InputError
from groundstation.patterns import (ALLOWED_KEYS, LIBRARY_NAMES, build_pattern, elastic_scale, inside_lattice,
                                    intersection, lattice_points, library_shape, moving_sdf, pattern_area,
                                    sized_to_area)


def _grid(pattern, pad=0.5, spacing=0.05):
    xmin, ymin, xmax, ymax = pattern.bounds
    return lattice_points((xmin - pad, ymin - pad, xmax + pad, ymax + pad), spacing)


@pytest.mark.parametrize("agents", [30, 100])
@pytest.mark.parametrize("name", LIBRARY_NAMES)
def test_sizing_by_agents_hits_n_times_a0_within_2_percent(name, agents):
    pattern = build_pattern({"name": name}, agents=agents)
    assert pattern_area(pattern) == pytest.approx(agents * 0.6, rel=0.02)


@pytest.mark.parametrize("desc", [
    {"name": "A", "area": 12.5, "rotation": 17, "centre": [3.3, -1.2]},
    {"name": "star", "area": 7.0, "centre": [-4, 4]},
    {"name": "8", "area": 9.0},  # 15 drones
    {"polygon": [[0, 0], [4, 0], [4, 3], [2, 1], [0, 3]], "area": 5.0},
    {"union": [{"name": "circle", "size": 2, "centre": [-1, 0]}, {"name": "square", "size": 2, "centre": [1, 0]}], "area": 20.0},
])
def test_sizing_to_an_area_within_2_percent(desc):
    assert pattern_area(build_pattern(desc)) == pytest.approx(desc["area"], rel=0.02)


def test_area_per_agent_and_the_lattice_step_limit_of_an_aligned_square():
    assert pattern_area(build_pattern("circle", agents=20, area_per_agent=1.5)) == pytest.approx(30.0, rel=0.02)
    # a centred axis-aligned square holds (2k + 1)^2 lattice points: 9 m^2 is 59^2 or 61^2 points, 3.3 % either way
    square = build_pattern("square", agents=15)
    assert round(pattern_area(square) / 0.0025) in (59 ** 2, 61 ** 2)


def test_size_means_height_for_letters_and_diameter_for_the_circle():
    a = build_pattern({"name": "a", "size": 4.0})
    assert a.bounds[3] - a.bounds[1] == pytest.approx(4.0)
    c = build_pattern({"name": "Circle", "size": 3.0, "centre": [1, 2]})
    assert c.bounds == pytest.approx((-0.5, 0.5, 2.5, 3.5))
    assert c.centre == pytest.approx((1.0, 2.0))


def test_centre_rotation_and_string_descriptions():
    p = _grid(build_pattern({"name": "E", "size": 3}), pad=6.0)
    moved = build_pattern({"name": "E", "size": 3, "centre": [2, -1], "rotation": 90})
    rot90 = torch.tensor([[0.0, -1.0], [1.0, 0.0]], dtype=torch.float64)
    expected = library_shape("E").sdf(((p - torch.tensor([2.0, -1.0], dtype=torch.float64)) @ rot90) / 3) * 3
    torch.testing.assert_close(moved.sdf(p), expected)
    assert build_pattern("A", agents=30) == build_pattern({"name": "A"}, agents=30)


def test_union_and_intersection_agree_with_the_boolean_of_the_parts():
    parts = [{"name": "circle", "size": 3, "centre": [-0.8, 0]}, {"name": "star", "size": 3.5, "centre": [0.8, 0.3], "rotation": 10},
             {"polygon": [[-2, -2], [2, -2], [0, 0.5]]}]
    built = [build_pattern(d) for d in parts]
    u, i = build_pattern({"union": parts}), build_pattern({"intersection": parts})
    g = _grid(u)
    inside_parts = torch.stack([b.sdf(g) < 0 for b in built])
    assert torch.equal(u.sdf(g) < 0, inside_parts.any(0))
    assert torch.equal(i.sdf(g) < 0, inside_parts.all(0))
    assert inside_parts.all(0).sum() > 100 and (inside_parts.any(0) & ~inside_parts.all(0)).sum() > 100
    # the union is exact outside: its distance is the nearest part's
    outside = u.sdf(g) > 0
    torch.testing.assert_close(u.sdf(g)[outside], torch.stack([b.sdf(g) for b in built]).min(0).values[outside])


def test_nested_composition_scales_as_a_whole():
    desc = {"union": [{"name": "O", "size": 2, "centre": [-1, 0]}, {"name": "circle", "size": 1, "centre": [1, 0]}],
            "scale": 2, "centre": [10, 0]}
    p = _grid(build_pattern(desc))
    ref = build_pattern({"union": desc["union"]})
    torch.testing.assert_close(build_pattern(desc).sdf(p), 2 * ref.sdf((p - torch.tensor([10.0, 0.0], dtype=torch.float64)) / 2))


def test_elastic_scale_keeps_density_and_centre():
    a = build_pattern({"name": "A", "centre": [5, 5]}, agents=30)
    shrunk = elastic_scale(a, 15, 30)  # s = sqrt(N / N_ref)
    assert shrunk.centre == pytest.approx(a.centre)
    assert pattern_area(shrunk) / 15 == pytest.approx(pattern_area(a) / 30, rel=0.02)
    p = _grid(a)
    s = math.sqrt(0.5)
    c = torch.tensor([5.0, 5.0], dtype=torch.float64)
    torch.testing.assert_close(shrunk.sdf(p), s * a.sdf((p - c) / s + c))  # Phi_s(p) = s Phi(p / s) about the centre


def test_moving_pattern_is_phi_of_p_minus_c_t():
    star = build_pattern({"name": "star", "size": 2})
    t = torch.arange(5, dtype=torch.float64)
    c_t = torch.stack([0.5 * t, torch.sin(t)], dim=-1)  # [T, 2]
    p = torch.randn(5, 7, 2, dtype=torch.float64, generator=torch.Generator().manual_seed(0))  # [T, N, 2]
    phi = moving_sdf(star, p, c_t[:, None, :])
    for k in range(5):
        torch.testing.assert_close(phi[k], star.sdf(p[k] - c_t[k]))
        torch.testing.assert_close(phi[k], star.translated(c_t[k].tolist()).sdf(p[k]))


def test_an_empty_pattern_is_refused_when_built_and_when_sized():
    apart = [{"name": "circle", "size": 1, "centre": [-3, 0]}, {"name": "circle", "size": 1, "centre": [3, 0]}]
    with pytest.raises(InputError, match="pattern: the pattern is empty"):  # a mission validated with it
        build_pattern({"intersection": apart})
    with pytest.raises(InputError, match="pattern: the pattern is empty"):
        build_pattern({"name": "circle", "scale": 1e-9, "centre": [0.01, 0.01]})  # between the lattice's points
    with pytest.raises(ValueError, match="empty"):
        sized_to_area(intersection(*(build_pattern(d) for d in apart)), 5.0)


def test_a_pattern_too_large_to_sample_is_refused_before_its_lattice_is_allocated():
    with pytest.raises(InputError, match=r"pattern.area: the pattern spans .* too large to sample"):
        build_pattern({"name": "circle", "area": 1e9})  # 4 TB of lattice points
    with pytest.raises(InputError, match=r"the pattern spans 10000 x 10000 m: too large"):
        build_pattern({"polygon": [[0, 0], [10000, 0], [10000, 10000], [0, 10000]], "scale": 1})


@pytest.mark.parametrize("desc, kwargs, message", [
    ({"union": [{"name": "A", "size": 2}, {"name": "circle", "size": -3}]}, {},
     "pattern.union[1].size: expected a positive number, found -3"),
    ({"name": "A", "size": 2, "colour": "red"}, {}, f"pattern: unknown key 'colour'; allowed keys: {', '.join(ALLOWED_KEYS)}"),
    ({"name": "hexagon", "size": 2}, {}, f"pattern.name: unknown shape 'hexagon'; library: {', '.join(LIBRARY_NAMES)}"),
    ({"name": "A"}, {}, "pattern: give size or area"),
    ({"name": "A", "polygon": [[0, 0], [1, 0], [0, 1]]}, {}, "pattern: expected exactly one of name, polygon, union, intersection; found name, polygon"),
    ({"size": 3}, {}, "found none"),
    ({"name": "A", "size": 2, "area": 3}, {}, "pattern: give at most one of size, area, scale; found size, area"),
    ({"polygon": [[0, 0], [1, 0], [0, 1]], "size": 2}, {}, "pattern.size: size applies to named shapes only"),
    ({"name": "A", "size": 2, "centre": [0, "x"]}, {}, "pattern.centre[1]: expected a number, found 'x'"),
    ({"name": "A", "size": 2, "centre": 3}, {}, "pattern.centre: expected [x, y] in metres, found 3"),
    ({"name": "A", "size": 2, "rotation": True}, {}, "pattern.rotation: expected a number, found True"),
    ({"polygon": [[0, 0], [2, 2], [2, 0], [0, 2]]}, {}, "pattern.polygon: the polygon is not simple"),
    ({"polygon": [[0, 0], [1, 0]]}, {}, "pattern.polygon: expected at least 3 vertices, found 2"),
    ({"polygon": [[0, 0], [1, 0], [1, 0], [0, 1]]}, {}, "pattern.polygon[2]: vertex repeats"),
    ({"polygon": [[0, 0], [1, 0], [2, 0]]}, {}, "pattern.polygon"),
    ({"intersection": []}, {}, "pattern.intersection: expected a non-empty list"),
    ({"union": [{"name": "A", "size": 1}, 7]}, {}, "pattern.union[1]: expected a shape name or a mapping, found 7"),
    ({"name": "A", "area": 1e-4}, {}, "pattern.area: cannot size"),
    ({"name": "A"}, {"agents": 0}, "agents: expected a positive whole number"),
    ([1, 2], {}, "pattern: expected a shape name or a mapping"),
])
def test_bad_descriptions_name_the_field(desc, kwargs, message):
    with pytest.raises(InputError) as info:
        build_pattern(desc, **kwargs)
    assert message in str(info.value)


def test_where_prefixes_the_field_path():
    with pytest.raises(InputError, match=r"^mission.phases\[2\].pattern.size: expected a positive number, found 0$"):
        build_pattern({"name": "A", "size": 0}, where="mission.phases[2].pattern")


def test_a_closed_ring_of_vertices_is_accepted():
    closed = build_pattern({"polygon": [[0, 0], [2, 0], [1, 2], [0, 0]]})
    assert pattern_area(closed) == pytest.approx(2.0, rel=0.03)
    assert inside_lattice(closed).shape[0] == pytest.approx(2.0 / 0.0025, rel=0.03)
