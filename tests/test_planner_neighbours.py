"""Neighbours: sensing radius, the cap, dead agents, one-cycle-old shared plans."""

import torch

from groundstation.planner import Entities, advance_plans, hold_plans, neighbour_entities, select_neighbours


def test_selection_respects_radius_cap_and_dead_agents():
    pos = torch.tensor([[[0.0, 0.0], [1.0, 0.0], [2.0, 0.0], [0.0, 5.0], [0.5, 0.0]]])
    alive = torch.tensor([[True, True, True, True, False]])
    index, valid = select_neighbours(pos, alive, sensing_radius=2.5, max_neighbours=2)
    assert index.shape == (1, 5, 2)
    assert index[0, 0].tolist() == [1, 2] and valid[0, 0].all()  # the dead agent 4 at 0.5 m is no neighbour
    assert not valid[0, 3].any()  # agent 3 is alone within 2.5 m
    assert not valid[0, 4].any()  # the dead have no neighbours


def test_ranking_by_closest_approach_of_the_plans():
    """An agent rushing in from afar is preferred over a nearer one that stays away."""
    pos = torch.tensor([[[0.0, 0.0], [1.0, 0.0], [2.5, 0.0]]])
    plans = hold_plans(pos, 4)
    plans[0, 2] = torch.tensor([[2.5, 0.0], [2.0, 0.0], [1.5, 0.0], [0.8, 0.0], [0.3, 0.0]])
    index, valid = select_neighbours(pos, None, 3.0, 1, plans)
    assert index[0, 0].tolist() == [2] and valid[0, 0].all()


def test_entities_come_from_the_shared_plans():
    pos = torch.tensor([[[0.0, 0.0], [1.0, 0.0]], [[0.0, 0.0], [9.0, 0.0]]])
    plans = torch.randn(2, 2, 6, 2)
    ents = neighbour_entities(pos, plans, None, 3.0, 4, 0.2)
    assert ents.mean.shape == (2, 2, 1, 6, 2) and ents.radius.shape == (2, 2, 1)
    torch.testing.assert_close(ents.mean[0, 0, 0], plans[0, 1])
    torch.testing.assert_close(ents.mean[0, 1, 0], plans[0, 0])
    assert ents.valid[0].all() and not ents.valid[1].any()  # 9 m apart: out of range


def test_plans_one_cycle_old_are_advanced_one_step():
    old = torch.tensor([[0.0, 0.0], [0.1, 0.0], [0.3, 0.0], [0.6, 0.0]])
    torch.testing.assert_close(advance_plans(old), torch.tensor([[0.1, 0.0], [0.3, 0.0], [0.6, 0.0], [0.9, 0.0]]))


def test_shared_entities_broadcast_over_agents():
    e = Entities.shared(torch.zeros(1, 3, 5, 2), radius=0.4, cov=torch.eye(2).expand(1, 3, 5, 2, 2))
    assert e.mean.shape == (1, 1, 3, 5, 2) and e.cov.shape == (1, 1, 3, 5, 2, 2)
    assert e.valid.all() and torch.all(e.radius == 0.4) and e.count == 3
