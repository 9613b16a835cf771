"""The sequencer's operator commands, on a sequencer that is not wired to a bus (its decisions, not its messages)."""

from __future__ import annotations

import logging
from types import SimpleNamespace

import pytest

from groundstation.bus.payloads import DronesCommand, KillCommand
from groundstation.mission import load_mission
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
    assert reply.message == "cf1 is not flying in the swarm"  # once, not "...; cf1 is not flying in the swarm"


def test_a_command_its_asker_gave_up_on_is_never_carried_out(sequencer, monkeypatch):
    """In lockstep the main loop holds commands until a tick: one that timed out must not run when it comes."""
    monkeypatch.setattr(seq_module, "COMMAND_TIMEOUT_S", 0.05)
    reply = sequencer._ask("land", DronesCommand(drones=()))  # nobody runs the main loop here
    assert not reply.ok and reply.message.endswith("it will not be carried out")
    kind, queued = sequencer.events.get_nowait()
    sequencer._handle(kind, queued)  # the main loop meets it later
    assert queued.reply is None and sequencer.stage == "waiting"


def test_the_main_loop_and_the_asker_cannot_both_claim_a_command():
    command = _Command("advance", None)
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
