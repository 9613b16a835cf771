"""The run summary (groundstation.runtime.summary): fixed field names, collisions and separation from sim truth."""

from __future__ import annotations

import dataclasses
import json

import pytest

from groundstation.bus.payloads import Event, LatencyStage, LinkStats, RadioStats, SimTruth
from groundstation.runtime.summary import (EVENTS_KEPT, PhaseRecord, RateAndLatency, TruthMonitor, geofence_holds,
                                           pattern_label, run_summary, tick_timeouts)

RADII = {"cf1": 0.2, "cf2": 0.2, "cf3": 0.2}
FIXED = {"mission", "completed", "phases", "survival", "collisions", "min_separation_m", "kills", "wall_time_s",
         "sim_time_s"}
PHASE_FIXED = {"name", "pattern", "start_s", "end_s", "converged", "coverage", "uniformity", "pattern_score",
               "agents_alive"}


def _truth(t: float, positions, crashed=()) -> SimTruth:
    return SimTruth(tick=int(t * 10), t_s=t, positions=positions, crashed=tuple(crashed))


def test_separation_is_the_closest_approach_of_drones_that_have_not_crashed():
    m = TruthMonitor(RADII)
    m.add(_truth(0.0, {"cf1": [0, 0, 1], "cf2": [1, 0, 1], "cf3": [0, 0.8, 1]}))
    m.add(_truth(0.1, {"cf1": [0, 0, 1], "cf2": [0.5, 0, 1], "cf3": [0, 0.8, 1]}))
    # a landed drone under a flying one is 1 m away in 3-D
    m.add(_truth(0.2, {"cf1": [0, 0, 0], "cf2": [0.05, 0, 1], "cf3": [2, 2, 1]}))
    assert m.min_separation_m == pytest.approx(0.5) and m.closest_pair == ("cf1", "cf2")
    assert m.closest_sim_s == pytest.approx(0.1)
    assert m.collided == set()


def test_contact_and_the_sims_crashes_count_each_collided_drone_once():
    m = TruthMonitor(RADII)
    m.add(_truth(0.0, {"cf1": [0, 0, 1], "cf2": [0.3, 0, 1], "cf3": [3, 0, 1]}))
    m.add(_truth(0.1, {"cf1": [0, 0, 1], "cf2": [0.3, 0, 1], "cf3": [3, 0, 1]}, crashed=["cf1", "cf2"]))
    m.add_crash(Event(kind="crash", stamp_s=0.15, source="sim", message="", drone="cf3",
                      data={"other": "pillar", "kind": "drone-obstacle", "distance_m": 0.3}))
    assert m.collided == {"cf1", "cf2", "cf3"} and m.min_separation_m == pytest.approx(0.3)


def test_a_drone_drone_crash_between_truth_samples_enters_the_minimum_separation():
    m = TruthMonitor(RADII)
    m.add(_truth(0.0, {"cf1": [0, 0, 1], "cf2": [0.6, 0, 1]}))
    m.add_crash(Event(kind="crash", stamp_s=0.05, source="sim", message="", drone="cf1",
                      data={"other": "cf2", "kind": "drone-drone", "distance_m": 0.398}))
    assert m.collided == {"cf1", "cf2"} and m.min_separation_m == pytest.approx(0.398)
    assert m.closest_pair == ("cf1", "cf2") and m.closest_sim_s == pytest.approx(0.05)


def test_the_summary_has_the_fixed_fields_and_is_json():
    rates = RateAndLatency()
    for hz in (9.0, 11.0, 10.0):
        rates.add_rate("cf1", hz)
    link = LinkStats(drone="cf1", uri="radio://0/80/2M/E7E7E7E701", sent=10, acked=10, ack_rate=1.0, latency_ms_mean=2.0,
                     latency_ms_max=3.0, frame_latency_ms_p50=20.0, frame_latency_ms_p95=30.0)
    rates.add_radio(RadioStats(radio="radio://0/80/2M", stamp_s=1.0, window_s=0.5, packets_per_s=100.0, budget_used=0.1,
                               links=(link,), run_frame_latency_ms_p50=21.0, run_frame_latency_ms_p95=33.0,
                               run_stages=(LatencyStage(stage="tracking", p50_ms=4.0, p95_ms=8.0),
                                           LatencyStage(stage="planning", p50_ms=11.0, p95_ms=19.0, cpu_p50_ms=7.0,
                                                        cpu_p95_ms=8.0),
                                           LatencyStage(stage="delivery", p50_ms=6.0, p95_ms=9.0))))
    truth = TruthMonitor(RADII)
    truth.add(_truth(0.0, {"cf1": [0, 0, 1], "cf2": [1, 0, 1], "cf3": [0, 1, 1]}))
    phase = PhaseRecord(name="A", pattern=pattern_label({"name": "A", "area": 4.5}), start_s=0.0, end_s=12.0,
                        converged=True, coverage=0.95, uniformity=0.8, pattern_score=1.0, agents_alive=3,
                        ended_by="converged")
    summary = run_summary(mission="m", completed=True, phases=[phase], drones=3, truth=truth,
                          kills=[{"drone": "cf3", "at_s": 5.0, "mode": "land"}], wall_time_s=20.0, sim_time_s=15.0,
                          clock="lockstep", rates=rates, tick_timeouts=tick_timeouts(), geofence=geofence_holds())
    assert FIXED <= set(summary) and PHASE_FIXED <= set(summary["phases"][0])
    assert summary["survival"] == 1.0 and summary["collisions"] == 0 and summary["min_separation_m"] == 1.0
    assert summary["closest_pair"] == ["cf1", "cf2"] and summary["closest_at_sim_s"] == 0.0
    assert summary["phases"][0]["pattern"] == "A"
    assert summary["planner_hz"]["per_drone_median"] == {"cf1": 10.0} and summary["latency_ms"]["p95"] == 33.0
    assert rates.latency_ms("cf1") == 30.0 and rates.latency_ms("cf2") is None
    assert summary["latency_ms"]["stages"] == {"tracking": {"p50": 4.0, "p95": 8.0},
                                               "planning": {"p50": 11.0, "p95": 19.0, "cpu_p50": 7.0, "cpu_p95": 8.0},
                                               "delivery": {"p50": 6.0, "p95": 9.0}}
    assert summary["tick_timeouts"] == {"count": 0, "first": []} and summary["geofence"] == {"count": 0, "first": []}
    assert summary["link_errors"] == {"count": 0, "per_drone": {}} and rates.ack_rate == {"cf1": 1.0}
    failing = dataclasses.replace(link, drone="cf2", ack_rate=None, errors=3, last_error="Too many packets lost")
    rates.add_radio(RadioStats(radio="radio://0/80/2M", stamp_s=1.5, window_s=0.5, packets_per_s=100.0,
                               budget_used=0.1, links=(link, failing)))
    assert rates.figures()["link_errors"] == {"count": 3, "per_drone": {"cf2": {"errors": 3,
                                                                                 "last_error": "Too many packets lost"}}}
    assert json.loads(json.dumps(summary)) == summary


def test_tick_timeouts_count_each_tick_once_and_list_the_first_events_of_either_source():
    def timeout(tick: int, source: str) -> Event:
        return Event(kind="tick_timeout", stamp_s=0.1 * tick, source=source, message=f"tick {tick}: {source} went on",
                     data={"tick": tick, "waited_s": 10.0, "drones": ["cf2"]})

    timeouts = tick_timeouts()
    for tick in range(3, 3 + EVENTS_KEPT + 5):
        timeouts.add(timeout(tick, "radio"))  # the radio gives up first (half the sim's timeout) ...
        if tick == 3:
            timeouts.add(timeout(tick, "sim"))  # ... and the sim, on the same tick, after it
    figures = timeouts.figures()
    assert figures["count"] == EVENTS_KEPT + 5 and len(figures["first"]) == EVENTS_KEPT
    assert figures["first"][:2] == [{"tick": 3, "sim_s": pytest.approx(0.3), "source": "radio",
                                     "message": "tick 3: radio went on"},
                                    {"tick": 3, "sim_s": pytest.approx(0.3), "source": "sim",
                                     "message": "tick 3: sim went on"}]


def test_geofence_holds_count_every_excursion_with_the_drone_and_how_far_out():
    holds = geofence_holds()
    for k, (drone, outside) in enumerate((("cf2", 0.4), ("cf2", 0.6), ("cf5", 0.1))):
        holds.add(Event(kind="geofence", stamp_s=k, source="radio", drone=drone, message=f"{drone} out",
                        data={"drone": drone, "outside_m": outside}))
    assert holds.figures() == {"count": 3, "first": [
        {"drone": "cf2", "outside_m": 0.4, "sim_s": 0.0, "source": "radio", "message": "cf2 out"},
        {"drone": "cf2", "outside_m": 0.6, "sim_s": 1.0, "source": "radio", "message": "cf2 out"},
        {"drone": "cf5", "outside_m": 0.1, "sim_s": 2.0, "source": "radio", "message": "cf5 out"}]}
