"""Wall-clock mode: a worker planning under the mission's rate is reported once, and again only after it recovered."""

from __future__ import annotations

import pytest

from groundstation.runtime.slow_planners import MIN_CYCLES, SlowPlanners


def test_a_worker_under_the_rate_is_reported_once_then_its_recovery():
    watch = SlowPlanners(target_hz=10.0)
    assert watch.update("w1", 10.0, cycle=40) is None
    assert watch.update("w1", 6.7, cycle=45) == "slow"
    assert watch.update("w1", 7.4, cycle=50) is None  # still slow: no second report
    assert watch.update("w1", 9.5, cycle=55) is None  # above the threshold, not yet recovered (no flapping)
    assert watch.update("w1", 9.9, cycle=60) == "recovered"
    assert watch.update("w1", 8.0, cycle=65) == "slow"


def test_workers_are_followed_apart_and_the_first_cycles_do_not_count():
    watch = SlowPlanners(target_hz=10.0)
    assert watch.update("w2", 3.0, cycle=MIN_CYCLES - 1) is None  # a rate over too few cycles to tell
    assert watch.update("w2", 5.0, cycle=MIN_CYCLES) == "slow"
    assert watch.update("w3", 10.0, cycle=MIN_CYCLES) is None
    assert watch.slow == {"w2"}


def test_a_target_rate_must_be_positive():
    with pytest.raises(ValueError, match="target_hz"):
        SlowPlanners(target_hz=0.0)


def test_the_sequencer_reports_a_slow_worker_as_an_event_in_wall_clock_mode_only():
    from types import SimpleNamespace

    from groundstation.bus.payloads import WorkerRate
    from groundstation.processes.sequencer import Sequencer
    from groundstation.runtime.summary import RateAndLatency

    rate = WorkerRate(worker="w2", cycle=60, planner_hz=6.7, drones=("cf4", "cf5"))

    def events_of(lockstep: bool) -> list[tuple[str, str, dict]]:
        seq = object.__new__(Sequencer)  # the rate path alone: no session, no mission run
        events: list[tuple[str, str, dict]] = []
        seq.lockstep, seq.slow_planners, seq.rates, seq._rated = lockstep, SlowPlanners(10.0), RateAndLatency(), {}
        seq.newest_rates = SimpleNamespace(latest=lambda: {"w2": rate})
        seq._event = lambda kind, message, drone=None, **data: events.append((kind, message, data))
        seq._take_rates()
        seq._take_rates()  # the same report again: taken once
        assert seq.rates.planner_hz == {"cf4": 6.7, "cf5": 6.7}
        return events

    assert events_of(lockstep=True) == []  # the lockstep clock waits for the planners: nothing to warn of
    events = events_of(lockstep=False)
    assert [(kind, data["worker"], data["drones"]) for kind, _, data in events] == [("planner_slow", "w2",
                                                                                   ["cf4", "cf5"])]
    assert "6.7 Hz" in events[0][1] and "10 Hz" in events[0][1]
