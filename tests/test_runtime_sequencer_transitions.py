"""Phase triggers (groundstation.runtime.transitions): converged / timeout / waypoint / operator and the safety cap."""

from __future__ import annotations

import pytest

from groundstation.mission import ConvergedTrigger, OperatorTrigger, Phase, TimeoutTrigger, WaypointTrigger
from groundstation.runtime.transitions import PhaseWatch


def _phase(trigger, timeout_s=None) -> Phase:
    return Phase(name="A", pattern="A", trigger=trigger, timeout_s=timeout_s)


def _feed(watch: PhaseWatch, samples, operator_at=None):
    """samples: [(t, coverage)] -> the first PhaseEnd (or None)."""
    for t, c in samples:
        end = watch.update(t, c, operator=operator_at is not None and t >= operator_at)
        if end is not None:
            return end
    return None


def test_converged_needs_the_coverage_held_for_hold_s():
    watch = PhaseWatch(_phase(ConvergedTrigger(type="converged", coverage=0.9, hold_s=1.0)), started_s=10.0)
    # above at 11.0, a dip at 11.5 restarts the hold, above again from 11.6: ends at 12.6, not at 12.0
    samples = [(10.0 + 0.1 * k, 0.95 if k >= 10 and k != 15 else 0.5) for k in range(40)]
    end = _feed(watch, samples)
    assert end is not None and end.reason == "converged" and end.converged and end.by_trigger
    assert end.t_s == pytest.approx(12.6)


def test_converged_phase_hitting_its_cap_is_not_ended_by_its_trigger():
    watch = PhaseWatch(_phase(ConvergedTrigger(type="converged"), timeout_s=5.0), started_s=0.0)
    end = _feed(watch, [(0.1 * k, 0.8) for k in range(100)])
    assert end.reason == "cap" and not end.by_trigger and not end.converged and end.t_s == pytest.approx(5.0)


def test_timeout_trigger_ends_after_after_s_and_reports_whether_the_swarm_formed_the_pattern():
    formed = _feed(PhaseWatch(_phase(TimeoutTrigger(type="timeout", after_s=3.0)), 1.0), [(1 + 0.1 * k, 0.93) for k in range(50)])
    assert formed.reason == "timeout" and formed.t_s == pytest.approx(4.0) and formed.converged
    short = _feed(PhaseWatch(_phase(TimeoutTrigger(type="timeout", after_s=3.0)), 1.0), [(1 + 0.1 * k, 0.7) for k in range(50)])
    assert short.reason == "timeout" and not short.converged


def test_waypoint_trigger_ends_when_the_path_is_done():
    watch = PhaseWatch(_phase(WaypointTrigger(type="waypoint")), started_s=0.0, path_end_s=7.5)
    end = _feed(watch, [(0.5 * k, 0.95) for k in range(40)])
    assert end.reason == "waypoint" and end.t_s == pytest.approx(7.5)


def test_operator_trigger_ends_only_when_asked():
    watch = PhaseWatch(_phase(OperatorTrigger(type="operator")), started_s=0.0)
    assert _feed(watch, [(0.1 * k, 1.0) for k in range(100)]) is None
    end = _feed(watch, [(10 + 0.1 * k, 1.0) for k in range(10)], operator_at=10.3)
    assert end.reason == "operator" and end.t_s == pytest.approx(10.3)


def test_an_operator_request_does_not_end_another_trigger_and_unknown_coverage_breaks_a_hold():
    watch = PhaseWatch(_phase(ConvergedTrigger(type="converged", coverage=0.9, hold_s=0.5)), started_s=0.0)
    assert watch.update(0.0, 0.95, operator=True) is None
    assert watch.update(0.4, None) is None  # no drone measured: the hold starts again
    assert watch.update(0.5, 0.95) is None and watch.update(0.9, 0.95) is None
    end = watch.update(1.0, 0.95)
    assert end.reason == "converged"
    assert watch.update(5.0, 0.0) is end  # an ended phase stays ended
