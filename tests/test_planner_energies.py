"""Each energy term equals its equation on hand-made points."""

import math
from dataclasses import replace

import pytest
import torch

from groundstation.patterns import Box, Circle, build_pattern
from groundstation.planner import Entities, PlannerConfig, PlanningContext, Rollout, pattern_batch
from groundstation.planner.energies import attraction, boundary, collision_distance, control_effort, repulsion, velocity
from groundstation.planner.unoccupied import exact_centroid, unoccupied_grid


def rollout_at(points: torch.Tensor, start=None, controls=None) -> Rollout:
    """A one-agent, one-step rollout whose K samples sit at points [K, 2] (B = N = H = 1)."""
    k = points.shape[0]
    pos = points.reshape(1, 1, 1, k, 2)
    start_pos = torch.zeros(1, 1, 2) if start is None else start.reshape(1, 1, 2)
    ctrl = torch.zeros(1, 1, 1, k, 2) if controls is None else controls.reshape(1, 1, 1, k, 2)
    state = torch.cat((pos, torch.zeros_like(pos)), dim=-1)
    return Rollout(start=torch.cat((start_pos, torch.zeros_like(start_pos)), -1), start_position=start_pos,
                   states=state, step_positions=pos, controls=ctrl, dt=0.1)


def test_boundary_is_eq_psi_boundary():
    cfg = PlannerConfig.from_mapping({"boundary": {"weight": 2.0, "kappa": 3.0, "linear": 0.5, "margin": 0.1}})
    ctx = PlanningContext(pattern=Circle((0.0, 0.0), 1.0), occupants=torch.zeros(1, 0, 2))
    points = torch.tensor([[0.0, 0.0], [0.85, 0.0], [1.5, 0.0], [0.0, -3.0]])  # Phi = -1, -0.15, 0.5, 2
    e = boundary.energy(rollout_at(points), ctx, cfg).flatten()
    phi_b = torch.tensor([0.0, 0.0, 0.6, 2.1])
    torch.testing.assert_close(e, 2.0 * (3.0 * phi_b**2 + 0.5 * phi_b))


def hand_mean_shift(p, points, h):
    """eq:attraction / eq:ms_neighbor written as the sums they are."""
    w = [math.exp(-((p[0] - g[0]) ** 2 + (p[1] - g[1]) ** 2) / (2 * h * h)) for g in points]
    cx = sum(wi * g[0] for wi, g in zip(w, points)) / sum(w)
    cy = sum(wi * g[1] for wi, g in zip(w, points)) / sum(w)
    return cx - p[0], cy - p[1]


def test_unoccupied_points_are_inside_and_away_from_every_agent():
    square = Box((0.0, 0.0), (0.5, 0.5))
    occupants = torch.tensor([[[-0.5, -0.5]]])
    grid = unoccupied_grid(square, occupants, None, r_occupy=0.45, spacing=0.25, margin=0.5)
    points = grid.points[grid.unoccupied[0].flatten()]
    expected = [(x, y) for x in (-0.25, 0.0, 0.25) for y in (-0.25, 0.0, 0.25) if math.hypot(x + 0.5, y + 0.5) > 0.45]
    assert sorted(map(tuple, points.tolist())) == sorted(expected)


def test_a_patterns_inside_nodes_are_found_once_while_the_swarm_moves(monkeypatch):
    from groundstation.planner import unoccupied
    calls = []
    sdf = unoccupied.sdf_per_problem
    monkeypatch.setattr(unoccupied, "sdf_per_problem", lambda *a: calls.append(1) or sdf(*a))
    square, same_square = Box((0.0, 0.0), (0.5, 0.5)), Box((0.0, 0.0), (0.5, 0.5))
    for x in (-0.5, 0.0, 0.3):  # the swarm moves; the pattern object stays
        occupants = torch.tensor([[[x, -0.5]]])
        grid = unoccupied_grid(square, occupants, None, r_occupy=0.45, spacing=0.25, margin=0.5)
        points = grid.points[grid.unoccupied[0].flatten()]
        expected = [(gx, gy) for gx in (-0.25, 0.0, 0.25) for gy in (-0.25, 0.0, 0.25)
                    if math.hypot(gx - x, gy + 0.5) > 0.45]
        assert sorted(map(tuple, points.tolist())) == sorted(expected)
    assert len(calls) == 1
    unoccupied_grid(same_square, occupants, None, r_occupy=0.45, spacing=0.25, margin=0.5)  # an equal, new object
    unoccupied_grid(square, occupants, None, r_occupy=0.45, spacing=0.1, margin=0.5)  # another grid
    assert len(calls) == 3


@pytest.mark.parametrize("method", ["exact", "field"])
def test_attraction_is_eq_psi_attract(method):
    square = Box((0.0, 0.0), (0.5, 0.5))
    cfg = PlannerConfig.from_mapping({"attraction": {"gain": 1.5, "bandwidth": 0.3, "r_occupy": 0.45, "grid_spacing": 0.25, "method": method}})
    ctx = PlanningContext(pattern=square, occupants=torch.tensor([[[-0.5, -0.5]]]))
    unocc = [(x, y) for x in (-0.25, 0.0, 0.25) for y in (-0.25, 0.0, 0.25) if math.hypot(x + 0.5, y + 0.5) > 0.45]
    # grid nodes, where the field is exact, and a point far outside (the field reads the nearest grid point there)
    points = torch.tensor([[0.0, 0.0], [-0.25, 0.25], [0.25, -0.25]] + ([[2.0, 1.0]] if method == "exact" else []))
    e = attraction.energy(rollout_at(points), ctx, cfg).flatten()
    expected = torch.tensor([1.5 * math.hypot(*hand_mean_shift(p, unocc, 0.3)) for p in points.tolist()])
    torch.testing.assert_close(e, expected, rtol=1e-4, atol=1e-5)


def test_attraction_field_agrees_with_the_exact_sums():
    """The per-cycle field (bilinear between nodes) against the exact sums at random rollout states."""
    pattern = build_pattern({"name": "A", "centre": [0, 0]}, agents=30)
    gen = torch.Generator().manual_seed(0)
    occupants = (torch.rand(1, 30, 2, generator=gen) - 0.5) * 5
    queries = (torch.rand(1, 4000, 2, generator=gen) - 0.5) * 9  # inside, around and beyond the pattern
    cfg = PlannerConfig()
    ctx = PlanningContext(pattern=pattern, occupants=occupants)
    field, has_f = attraction.mean_shift(queries, ctx, cfg)
    exact_cfg = cfg.with_(attraction=replace(cfg.attraction, method="exact"))
    exact, has_e = attraction.mean_shift(queries, ctx, exact_cfg)
    assert has_f.all() and has_e.all()
    err = (field.norm(dim=-1) - exact.norm(dim=-1)).abs()[0]
    inside = pattern.sdf(queries[0]) < 0
    # stated tolerance (docs/planner.md), h = 0.6 m on a 0.1 m grid: 1 cm on |a| inside the pattern,
    # 5 cm anywhere (outside, where the centroid swings between strokes and the boundary term dominates), 1 mm on average
    assert float(err[inside].max()) < 0.01
    assert float(err.max()) < 0.05
    assert float(err.mean()) < 0.001


def test_exact_centroid_without_unoccupied_points_is_flagged():
    grid = unoccupied_grid(Circle((0.0, 0.0), 0.3), torch.zeros(1, 1, 2), None, r_occupy=1.0, spacing=0.1, margin=0.2)
    centroid, has = exact_centroid(grid, torch.tensor([[[0.5, 0.5]]]), 0.5)
    assert not has.any()
    cfg = PlannerConfig()
    ctx = PlanningContext(pattern=Circle((0.0, 0.0), 0.3), occupants=torch.zeros(1, 1, 2))
    assert torch.all(attraction.energy(rollout_at(torch.tensor([[0.5, 0.5]])), ctx, cfg) == 0)


@pytest.mark.parametrize("method", ["exact", "field"])
def test_problems_sharing_pattern_and_swarm_share_one_grid_and_score_as_alone(method):
    """A worker's batch: problems 0, 1 and 3 form the same pattern object with the same swarm, problem 2 has
    another swarm and problem 4 another pattern. One grid row per distinct problem, and each problem's
    energy equals that of the problem planned alone."""
    cfg = PlannerConfig.from_mapping({"attraction": {"method": method}})
    a, circle = build_pattern({"name": "A", "centre": [0, 0]}, agents=8), Circle((0.5, 0.0), 1.0)
    gen = torch.Generator().manual_seed(3)
    swarm, other = (torch.rand(2, 8, 2, generator=gen) - 0.5) * 3
    occupants = torch.stack([swarm, swarm, other, swarm, swarm])
    valid = torch.ones(5, 8, dtype=torch.bool)
    valid[:, 7] = False  # a padding slot: what it holds must not tell problems apart
    occupants[1, 7] = 9.0
    patterns = [a, a, a, a, circle]
    ctx = PlanningContext(pattern=pattern_batch(patterns), occupants=occupants, occupant_valid=valid)
    grid = unoccupied_grid(ctx.pattern, occupants, valid, r_occupy=0.6, spacing=0.1, margin=0.5)
    assert grid.unoccupied.shape[0] == 3 and grid.rows.tolist()[0] == grid.rows.tolist()[1] == grid.rows.tolist()[3]
    points = (torch.rand(5, 1, 1, 64, 2, generator=gen) - 0.5) * 4
    batch = attraction.energy(rollout_from(points), ctx, cfg)
    for b in range(5):
        alone = PlanningContext(pattern=patterns[b], occupants=occupants[b : b + 1], occupant_valid=valid[b : b + 1])
        torch.testing.assert_close(batch[b : b + 1], attraction.energy(rollout_from(points[b : b + 1]), alone, cfg))


def rollout_from(positions: torch.Tensor) -> Rollout:
    """A rollout whose samples sit at positions [B, N=1, H=1, K, 2]."""
    b, k = positions.shape[0], positions.shape[3]
    state = torch.cat((positions, torch.zeros_like(positions)), dim=-1)
    start = torch.zeros(b, 1, 2)
    return Rollout(start=torch.cat((start, start), -1), start_position=start, states=state, step_positions=positions,
                   controls=torch.zeros(b, 1, 1, k, 2), dt=0.1)


def neighbour_entities_at(points, valid, radius=0.2):
    """Entities [1, 1, J, 2, 2] standing at points [J, 2] (steps 0 and 1)."""
    mean = torch.tensor(points).reshape(1, 1, -1, 1, 2).expand(1, 1, len(points), 2, 2).clone()
    return Entities(mean=mean, valid=torch.tensor(valid).reshape(1, 1, -1),
                    radius=torch.full((1, 1, len(points)), radius))


def test_repulsion_is_eq_psi_meanshift():
    cfg = PlannerConfig.from_mapping({"repulsion": {"gain": 2.0, "bandwidth": 0.5}})
    nb_points = [[1.0, 0.0], [0.0, 1.0], [5.0, 5.0]]
    ctx = PlanningContext(pattern=Circle((0.0, 0.0), 3.0), occupants=torch.zeros(1, 0, 2),
                          neighbours=neighbour_entities_at(nb_points, [True, True, False]))
    points = torch.tensor([[0.0, 0.0], [0.5, 0.2], [-1.0, 0.3]])
    e = repulsion.energy(rollout_at(points), ctx, cfg).flatten()
    expected = torch.tensor([-2.0 * math.hypot(*hand_mean_shift(p, nb_points[:2], 0.5)) for p in points.tolist()])
    torch.testing.assert_close(e, expected)


def test_collision_distance_barrier_and_crash():
    cfg = PlannerConfig.from_mapping({"agent_radius": 0.2, "collision": {"gain": 100.0, "margin": 0.3, "crash_penalty": 50.0}})
    ctx = PlanningContext(pattern=Circle((0.0, 0.0), 3.0), occupants=torch.zeros(1, 0, 2),
                          neighbours=neighbour_entities_at([[0.0, 0.0], [3.0, 0.0]], [True, False], radius=0.25),
                          obstacles=Entities.shared(torch.tensor([[[[10.0, 0.0], [10.0, 0.0]]]]), radius=0.5))
    # neighbour: contact 0.45 m, d_safe 0.75 m; obstacle: contact 0.7 m, d_safe 1.0 m
    points = torch.tensor([[1.0, 0.0], [0.6, 0.0], [0.3, 0.0], [2.9, 0.0], [9.2, 0.0], [9.5, 0.0]])
    e = collision_distance.energy(rollout_at(points, start=torch.tensor([1.0, 0.0])), ctx, cfg).flatten()
    # the invalid neighbour at (3, 0) is ignored
    expected = torch.tensor([0.0, 100 * 0.15**2, 100 * 0.45**2 + 50, 0.0, 100 * 0.2**2, 100 * 0.5**2 + 50])
    torch.testing.assert_close(e, expected)


def test_control_effort_is_u_R_u():
    cfg = PlannerConfig.from_mapping({"control_effort": {"weight": 0.5}, "dynamics": {"max_accel": 2.0}})
    u = torch.tensor([[1.0, 1.0], [2.0, 0.0]])
    ctx = PlanningContext(pattern=Circle((0.0, 0.0), 1.0), occupants=torch.zeros(1, 0, 2))
    e = control_effort.energy(rollout_at(torch.zeros(2, 2), controls=u), ctx, cfg).flatten()
    torch.testing.assert_close(e, torch.tensor([0.5 * 0.5, 0.5 * 1.0]))


def test_velocity_is_a_quadratic_speed_cost():
    cfg = PlannerConfig.from_mapping({"velocity": {"weight": 0.5, "scale": 2.0}})
    r = rollout_at(torch.zeros(2, 2))
    v = torch.tensor([[1.0, 1.0], [2.0, 0.0]]).reshape(1, 1, 1, 2, 2)
    r = Rollout(start=r.start, start_position=r.start_position, states=torch.cat((r.step_positions, v), dim=-1),
                step_positions=r.step_positions, controls=r.controls, dt=0.1)
    ctx = PlanningContext(pattern=Circle((0.0, 0.0), 1.0), occupants=torch.zeros(1, 0, 2))
    e = velocity.energy(r, ctx, cfg).flatten()
    torch.testing.assert_close(e, torch.tensor([0.5 * 2 / 4, 0.5 * 4 / 4]))
