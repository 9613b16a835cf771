"""The sequencer's operator commands, on a sequencer that is not wired to a bus (its decisions, not its messages)."""

from __future__ import annotations

import dataclasses
import logging
from types import SimpleNamespace

import pytest

from groundstation.bus.payloads import (AdvanceCommand, AssignmentReply, DronesCommand, Event, KillCommand,
                                        WorkerAnnouncement)
from groundstation.mission import load_mission
from groundstation.mission.schema import KillEvent
from groundstation.processes import sequencer as seq_module
from groundstation.processes.common import BusOptions
from groundstation.processes.sequencer import Sequencer, SequencerOptions, _Command

DEMO = "mission_files/demo.yaml"


@pytest.fixture
def sequencer() -> Sequencer:
    runtime = SimpleNamespace(session=None, log=logging.getLogger("test.sequencer"))
    return Sequencer(runtime, load_mission(DEMO), SequencerOptions(mission=DEMO, bus=BusOptions()), "")


def test_landing_one_drone_before_the_takeoff_does_not_end_the_mission(sequencer):
    """Nothing flies yet: cf2 is not every flying drone (it was, by an empty set, and the mission ended)."""
    reply = sequencer._command(_Command("land", DronesCommand(drones=("cf2",))))
    assert (reply.ok, reply.message) == (False, "landing nothing (not flying)")
    assert sequencer.stage == "waiting"


def test_a_kill_names_its_drones_and_each_counts_once(sequencer):
    assert sequencer._command(_Command("kill", KillCommand(drones=()))).message == "name the drones to kill"
    reply = sequencer._command(_Command("kill", KillCommand(drones=("cf1", "cf1"))))
    assert reply.message == "cf1 is not flying in the swarm (stage waiting)"  # once, not "...; cf1 is not ..."


def test_a_command_its_asker_gave_up_on_is_never_carried_out(sequencer):
    """In lockstep the main loop holds commands until a tick: one that timed out must not run when it comes."""
    reply = sequencer._ask("land", DronesCommand(drones=(), wait_s=0.05))  # nobody runs the main loop here
    assert not reply.ok and reply.message.endswith("it will not be carried out")
    kind, queued = sequencer.events.get_nowait()
    sequencer._handle(kind, queued)  # the main loop meets it later
    assert queued.reply is None and sequencer.stage == "waiting"


def test_the_main_loop_and_the_asker_cannot_both_claim_a_command():
    command = _Command("advance", AdvanceCommand())
    assert command.claim("running") and not command.claim("cancelled") and command.state == "running"


def test_a_drone_whose_motors_were_cut_before_the_takeoff_stays_on_the_ground(sequencer, monkeypatch):
    sent = []
    monkeypatch.setattr(sequencer, "_put", lambda key, payload: sent.append(payload))
    reply = sequencer._command(_Command("emergency", DronesCommand(drones=("cf4",))))
    assert reply.ok and sent[0].action == "emergency" and sent[0].drones == ("cf4",)
    assert sequencer._drone_state("cf4") == "killed"
    sequencer.dispatch.owner.update({d: "w1" for d in sequencer.mission.drone_names})
    sequencer._take_off()
    takeoff = sent[-1]
    assert takeoff.action == "takeoff" and "cf4" not in takeoff.drones and "cf4" not in sequencer.flying
    assert len(sequencer.flying) == len(sequencer.mission.drone_names) - 1


def _flying(sequencer: Sequencer, monkeypatch) -> list:
    """The sequencer in its first phase, every drone planned by worker w1; returns what it publishes."""
    sent: list = []
    monkeypatch.setattr(sequencer, "_put", lambda key, payload: sent.append(payload))
    sequencer.dispatch.join(WorkerAnnouncement(worker="w1", host="h", pid=1, capacity=6, device="cpu", started_s=0.0,
                                               drones=tuple(sequencer.mission.drone_names)))
    sequencer._take_off()
    sequencer._start_phase(0)
    return sent


def test_advance_ends_only_a_phase_whose_trigger_is_operator(sequencer, monkeypatch, tmp_path):
    _flying(sequencer, monkeypatch)  # demo.yaml's circle ends on convergence
    reply = sequencer._command(_Command("advance", AdvanceCommand()))
    assert (reply.ok, reply.message) == (False, "phase circle ends on converged, not operator: gs advance ends only "
                                                "phases whose trigger is operator")
    assert not sequencer.advance_requested
    operated = tmp_path / "operated.yaml"
    operated.write_text(open(DEMO).read().replace("trigger: {type: converged, coverage: 0.9, hold_s: 1.0}",
                                                  "trigger: {type: operator}", 1))
    by_hand = Sequencer(sequencer.rt, load_mission(operated), SequencerOptions(mission=str(operated),
                                                                               bus=BusOptions()), "")
    _flying(by_hand, monkeypatch)
    reply = by_hand._command(_Command("advance", AdvanceCommand()))
    assert (reply.ok, reply.message, by_hand.advance_requested) == (True, "phase circle will end", True)


def test_a_drone_whose_motors_were_cut_in_flight_is_killed_not_landed(sequencer, monkeypatch, quiet_bus):
    sent = _flying(sequencer, monkeypatch)
    reply = sequencer._command(_Command("emergency", DronesCommand(drones=("cf5",))))
    assert (reply.ok, reply.message, reply.drones) == (True, "motors cut: cf5", ("cf5",))
    assert any(p.action == "emergency" and p.drones == ("cf5",) for p in sent if hasattr(p, "action"))
    assert sequencer._drone_state("cf5") == "killed" and sequencer._drone_state("cf4") == "flying"


def test_a_drone_name_not_in_the_mission_is_refused_with_the_one_meant(sequencer):
    reply = sequencer._command(_Command("kill", KillCommand(drones=("CF2",))))
    assert (reply.ok, reply.message) == (False, "not a drone of mission demo: CF2 (did you mean 'cf2'?)")
    reply = sequencer._command(_Command("land", DronesCommand(drones=("cf2", "zz", "cf77"))))
    assert reply.message == "not drones of mission demo: zz, cf77"  # nothing close to either


def test_a_sequencer_goes_on_from_the_epoch_a_joining_worker_already_counts(sequencer, monkeypatch):
    """A worker that planned for an earlier sequencer of the mission refuses epochs below its own as stale."""
    asked = []

    def fake_call(_session, _key, request, reply_type, timeout):
        if reply_type is WorkerAnnouncement:
            reply = WorkerAnnouncement(worker="w1", host="h", pid=1, capacity=6, device="cpu", started_s=0.0, drones=())
        else:
            asked.append(request)
            reply = AssignmentReply(worker="w1", ok=True, drones=(), epoch=17, message="no change")
        return [SimpleNamespace(reply=reply, error=None)]

    monkeypatch.setattr(seq_module, "call", fake_call)
    monkeypatch.setattr(sequencer, "_put", lambda key, payload: None)
    sequencer._worker_up("w1")
    sequencer._place(["cf1"])
    assert [(r.action, r.epoch) for r in asked] == [("query", 1), ("dispatch", 18)]


@pytest.fixture
def quiet_bus(monkeypatch):
    """No worker answers an assignment (this sequencer has no bus): drones that leave the swarm land by radio."""
    monkeypatch.setattr(seq_module, "call", lambda *args, **kwargs: [])


def test_with_no_drone_able_to_fly_there_is_no_takeoff_and_the_mission_ends(sequencer, monkeypatch):
    sent = []
    monkeypatch.setattr(sequencer, "_put", lambda key, payload: sent.append(payload))
    for d in sequencer.mission.drone_names:
        sequencer._command(_Command("emergency", DronesCommand(drones=(d,))))
    sequencer.dispatch.owner.update({d: "w1" for d in sequencer.mission.drone_names})
    sequencer._take_off()
    assert not any(getattr(p, "action", None) == "takeoff" for p in sent)  # an empty one would lift every drone
    assert (sequencer.stage, sequencer.completed) == ("done", False)


def test_a_crash_kill_in_the_takeoff_lands_the_drone_the_watchdog_does_not_guard(sequencer, monkeypatch):
    sent = []
    monkeypatch.setattr(sequencer, "_put", lambda key, payload: sent.append(payload))
    monkeypatch.setattr(sequencer, "_crash_worker", lambda worker: (True, f"worker {worker} killed"))
    sequencer.dispatch.owner.update({d: "w1" for d in sequencer.mission.drone_names})
    sequencer._take_off()
    assert sequencer._command(_Command("kill", KillCommand(drones=("cf2",), mode="crash"))).ok
    assert [(p.action, p.drones) for p in sent if getattr(p, "action", None) == "land"] == [("land", ("cf2",))]


def _step(sequencer: Sequencer, monkeypatch) -> None:
    """One main-loop step with no bus: no states to refresh, no figures to measure."""
    monkeypatch.setattr(sequencer, "_refresh_states", lambda: None)
    monkeypatch.setattr(sequencer, "_measure", lambda: None)
    sequencer.step(sequencer.now_s + 0.1)


def test_killing_the_last_drone_ends_the_mission(sequencer, monkeypatch, quiet_bus):
    _flying(sequencer, monkeypatch)
    reply = sequencer._command(_Command("kill", KillCommand(drones=tuple(sequencer.mission.drone_names))))
    _step(sequencer, monkeypatch)  # nobody left to hold a descent: straight to the landing
    assert reply.ok and sequencer.stage == "landing" and sequencer.completed is False
    assert [(r.name, r.ended_by) for r in sequencer.records] == [("circle", "aborted")]


def test_in_the_final_descent_land_changes_nothing_kill_is_refused_and_emergency_is_not_a_completion(
        sequencer, monkeypatch, quiet_bus):
    _flying(sequencer, monkeypatch)
    sequencer._hold(completed=True)  # the last phase ended by its trigger
    reply = sequencer._command(_Command("land", DronesCommand()))
    assert (reply.ok, reply.message) == (True, "every drone is landing already (stage settling)")
    assert sequencer.completed is True
    refused = sequencer._command(_Command("kill", KillCommand(drones=("cf3",))))
    assert (refused.ok, refused.message) == (False, "cf3 is not flying in the swarm (stage settling)")
    sequencer._command(_Command("emergency", DronesCommand()))
    assert sequencer.completed is False  # they fell


def test_a_drone_told_to_land_is_landing_until_it_is_low_and_a_cut_one_is_a_kill(sequencer, monkeypatch, quiet_bus):
    _flying(sequencer, monkeypatch)
    sequencer.states["cf1"] = SimpleNamespace(position=(0.5, 0.0, 0.6), lost=False)
    assert sequencer._command(_Command("land", DronesCommand(drones=("cf1",)))).ok
    assert sequencer._drone_state("cf1") == "landing"
    sequencer.states["cf1"] = SimpleNamespace(position=(0.5, 0.0, 0.05), lost=False)
    assert sequencer._drone_state("cf1") == "landed"
    sequencer._command(_Command("emergency", DronesCommand(drones=("cf4",))))
    assert [(k["drone"], k["mode"], k["source"], k["worker"]) for k in sequencer.kills] == [
        ("cf4", "emergency", "operator", "w1")]


def test_the_operator_is_told_once_when_no_worker_has_joined(sequencer, monkeypatch):
    sent = []
    monkeypatch.setattr(sequencer, "_put", lambda key, payload: sent.append(payload))
    sequencer.options = dataclasses.replace(sequencer.options, worker_wait_s=0.0)
    sequencer.processes = SimpleNamespace(alive=set())  # the radio and the tracker are not up either
    for _ in range(3):
        assert not sequencer._ready_to_fly()
    told = [p for p in sent if getattr(p, "kind", None) == "workers_missing"]
    assert len(told) == 1 and told[0].data["drones"] == list(sequencer.mission.drone_names)
    assert "the swarm waits for one" in told[0].message


def test_an_event_that_takes_the_last_drone_ends_the_mission_once(sequencer, monkeypatch, quiet_bus, tmp_path):
    """The phase's trigger firing in the same step must not record it again and start the next with nobody."""
    _flying(sequencer, monkeypatch)
    for d in sequencer.mission.drone_names[:-1]:
        sequencer._command(_Command("kill", KillCommand(drones=(d,))))
    last = sequencer.mission.drone_names[-1]
    sequencer.mission = dataclasses.replace(sequencer.mission, events=(KillEvent(at_s=0.0, kill=(last,)),))
    _step(sequencer, monkeypatch)
    assert sequencer.stage == "landing" and [r.ended_by for r in sequencer.records] == ["aborted"]


def test_a_worker_dying_with_the_last_drone_ends_the_mission(sequencer, monkeypatch, quiet_bus):
    _flying(sequencer, monkeypatch)
    sequencer._worker_down("w1")  # it planned every drone; on_death: land
    assert not sequencer.flying
    _step(sequencer, monkeypatch)
    assert sequencer.stage == "landing" and sequencer.completed is False
    assert [(r.name, r.ended_by) for r in sequencer.records] == [("circle", "aborted")]


def test_crash_kills_of_two_drones_of_one_worker_kill_it_once(sequencer, monkeypatch):
    _flying(sequencer, monkeypatch)
    killed = []
    monkeypatch.setattr(sequencer, "_crash_worker", lambda worker: (killed.append(worker) or True, f"{worker} killed"))
    reply = sequencer._command(_Command("kill", KillCommand(drones=("cf1", "cf2"), mode="crash")))
    assert reply.ok and reply.drones == ("cf1", "cf2") and killed == ["w1"]
    assert reply.message == "w1 killed; worker w1 killed already"


def test_an_emergency_naming_every_flying_drone_records_each_as_a_kill(sequencer, monkeypatch, quiet_bus):
    _flying(sequencer, monkeypatch)
    sequencer._command(_Command("emergency", DronesCommand(drones=tuple(sequencer.mission.drone_names))))
    assert [k["drone"] for k in sequencer.kills] == list(sequencer.mission.drone_names)
    assert sequencer.stage == "landing" and sequencer.completed is False


def test_the_last_drones_to_leave_finish_their_planned_descents_before_the_swarm_lands(sequencer, monkeypatch):
    """A high-level land for them at once took them straight down onto the drones landed below (collisions)."""
    sent = _flying(sequencer, monkeypatch)
    monkeypatch.setattr(seq_module, "call", lambda _s, _k, request, *_a, **_kw: [SimpleNamespace(
        reply=AssignmentReply(worker="w1", ok=True, drones=(), epoch=request.epoch, message="ok"), error=None)])
    for d in sequencer.mission.drone_names:
        sequencer.states[d] = SimpleNamespace(position=(0.0, 0.0, 1.0), lost=False)
    assert sequencer._command(_Command("kill", KillCommand(drones=tuple(sequencer.mission.drone_names)))).ok
    assert set(sequencer.descending) == set(sequencer.mission.drone_names)  # each descends under its worker
    _step(sequencer, monkeypatch)
    _step(sequencer, monkeypatch)
    assert sequencer.stage == "settling" and not [p for p in sent if getattr(p, "action", None) == "land"]
    for d in sequencer.mission.drone_names:
        sequencer.states[d] = SimpleNamespace(position=(0.0, 0.0, 0.05), lost=False)  # down, each under its planner
    _step(sequencer, monkeypatch)
    assert not sequencer.descending and sequencer.stage == "landing"
    assert not [p for p in sent if getattr(p, "action", None) == "land" and p.drones]  # no straight-down land


def test_the_mission_ends_only_once_every_drone_that_flew_is_down(sequencer, monkeypatch, quiet_bus):
    _flying(sequencer, monkeypatch)
    for d in sequencer.mission.drone_names:
        sequencer.states[d] = SimpleNamespace(position=(0.0, 0.0, 0.05), lost=False)
    # a crash kill's, coming down under its watchdog
    sequencer.states["cf2"] = SimpleNamespace(position=(0.0, 0.0, 0.9), lost=False)
    sequencer._land_all(completed=False)
    sequencer.now_s = sequencer.land_end
    _step(sequencer, monkeypatch)
    assert sequencer.stage == "landing" and sequencer._drone_state("cf2") == "landing"
    assert sequencer._drone_state("cf1") == "landed"
    sequencer.states["cf2"] = SimpleNamespace(position=(0.0, 0.0, 0.05), lost=False)
    _step(sequencer, monkeypatch)
    assert sequencer.stage == "done"


def test_a_kill_that_acted_on_some_of_its_drones_succeeds_and_says_what_it_did_with_each(
        sequencer, monkeypatch, quiet_bus):
    _flying(sequencer, monkeypatch)
    sequencer._command(_Command("kill", KillCommand(drones=("cf1",))))
    reply = sequencer._command(_Command("kill", KillCommand(drones=("cf1", "cf2"))))
    assert (reply.ok, reply.message, reply.drones) == (True, "cf1 is not flying in the swarm; cf2 lands", ("cf2",))


def test_a_drone_the_radio_manager_landed_for_silence_leaves_the_swarm_without_another_land(sequencer, monkeypatch,
                                                                                             quiet_bus):
    sent = _flying(sequencer, monkeypatch)
    sequencer._on_event("gs/events", Event(kind="land", stamp_s=1.0, source="radio", drone="cf3",
                                           message="cf3: no setpoint for 1.00 s: the radio manager lands it"))
    sequencer._on_event("gs/events", Event(kind="land", stamp_s=1.0, source="radio", drone="nobody", message=""))
    while not sequencer.events.empty():
        sequencer._handle(*sequencer.events.get())
    assert "cf3" not in sequencer.flying and len(sequencer.flying) == len(sequencer.mission.drone_names) - 1
    assert not [p for p in sent if getattr(p, "action", None) == "land"]  # it is landing already
    assert sequencer.pattern.groups["default"].agents == len(sequencer.flying)  # the pattern rescaled
