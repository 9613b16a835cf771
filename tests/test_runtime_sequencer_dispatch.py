"""Dispatch bookkeeping (groundstation.runtime.dispatch): placing drones on live workers, deaths, retirement."""

from __future__ import annotations

from groundstation.bus.payloads import WorkerAnnouncement
from groundstation.runtime.dispatch import Dispatch

DRONES = ("cf1", "cf2", "cf3", "cf4", "cf5")


def _announce(name: str, capacity: int, drones=()) -> WorkerAnnouncement:
    return WorkerAnnouncement(worker=name, host="h", pid=1, capacity=capacity, device="cpu", started_s=0.0,
                              drones=tuple(drones))


def test_drones_go_to_the_worker_with_most_spare_capacity_first_announced_winning_ties():
    d = Dispatch(DRONES)
    d.join(_announce("w1", 2))
    d.join(_announce("w2", 2))
    d.join(_announce("w3", 1))
    plan = d.plan(d.unplaced())
    # cf1 -> w1 (2 spare), cf2 -> w2 (2), then all have 1: cf3 -> w1, cf4 -> w2, cf5 -> w3
    assert plan == [("w1", ("cf1", "cf3")), ("w2", ("cf2", "cf4")), ("w3", ("cf5",))]
    assert d.unplaced() == list(DRONES)  # plan changes nothing


def test_drones_beyond_the_capacity_are_left_unplaced():
    d = Dispatch(DRONES)
    d.join(_announce("w1", 2))
    placement = d.plan(d.unplaced())
    assert placement == [("w1", ("cf1", "cf2"))]
    d.assign("w1", placement[0][1])
    assert d.unplaced() == ["cf3", "cf4", "cf5"] and d.workers["w1"].spare == 0
    assert d.plan(d.unplaced()) == []


def test_a_worker_keeps_the_drones_it_already_plans_unless_someone_else_has_them():
    d = Dispatch(DRONES)
    assert d.join(_announce("w1", 2, ["cf1", "cf2"])) == []
    refused = d.join(_announce("w2", 3, ["cf2", "cf3", "zz9"]))
    assert refused == ["cf2", "zz9"]
    assert d.owner == {"cf1": "w1", "cf2": "w1", "cf3": "w2"}
    d.retire("cf4")
    assert d.join(_announce("w3", 1, ["cf4"])) == ["cf4"]


def test_a_dead_workers_drones_become_orphans_and_can_be_placed_again():
    d = Dispatch(DRONES)
    d.join(_announce("w1", 2, ["cf2", "cf1"]))
    d.join(_announce("w2", 3, ["cf3"]))
    assert d.lose("w1") == ["cf1", "cf2"]  # mission order
    assert d.lose("w1") == []
    assert "w1" not in d.workers and d.unplaced() == ["cf1", "cf2", "cf4", "cf5"]
    assert d.plan(["cf1", "cf2"]) == [("w2", ("cf1", "cf2"))]


def test_retired_drones_are_never_placed_and_release_frees_capacity():
    d = Dispatch(DRONES)
    d.join(_announce("w1", 2, ["cf1", "cf2"]))
    assert d.retire("cf1") == "w1" and d.workers["w1"].spare == 1
    assert "cf1" not in d.unplaced()
    assert d.release("cf2") == "w1" and d.unplaced()[0] == "cf2"
    assert d.release("cf5") is None


def test_assigning_a_drone_moves_it_from_its_previous_worker_and_epochs_grow():
    d = Dispatch(DRONES)
    d.join(_announce("w1", 2, ["cf1"]))
    d.join(_announce("w2", 2))
    d.assign("w2", ["cf1"])
    assert d.owner["cf1"] == "w2" and d.workers["w1"].drones == [] and d.workers["w2"].drones == ["cf1"]
    assert [d.next_epoch() for _ in range(3)] == [1, 2, 3]
