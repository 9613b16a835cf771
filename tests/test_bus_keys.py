"""Key expressions: one place, names that can be key chunks, parsers that invert the builders, QoS for each key."""

from __future__ import annotations

import pytest
from zenoh import CongestionControl, KeyExpr, Priority

from groundstation.bus import keys
from groundstation.bus.qos import TABLE, qos


def test_builders_and_parsers_invert_each_other():
    assert keys.state("cf3") == "swarm/cf3/state" and keys.drone_of_state("swarm/cf3/state") == "cf3"
    assert keys.setpoint("cf3") == "swarm/cf3/setpoint" and keys.drone_of_setpoint(keys.setpoint("cf3")) == "cf3"
    assert keys.plan("red", "cf3") == "swarm/red/cf3/plan" and keys.owner_of_plan("swarm/red/cf3/plan") == ("red", "cf3")
    assert keys.alive("cf3") == "swarm/alive/cf3" and keys.drone_of_alive("swarm/alive/cf3") == "cf3"
    assert keys.worker_of(keys.worker("w-1")) == "w-1" and keys.worker_of(keys.assignment("w-1")) == "w-1"
    assert keys.launch_kill("w-1") == "gs/launch/kill/w-1" and keys.worker_of(keys.launch_kill("w-1")) == "w-1"
    assert keys.air(80) == "sim/air/80" and keys.channel_of_air("sim/air/80") == 80


def test_group_plan_subscriptions_never_see_another_group():
    red = KeyExpr(keys.group_plans("red"))
    assert red.intersects(KeyExpr(keys.plan("red", "cf1")))
    assert not red.intersects(KeyExpr(keys.plan("blue", "cf7")))
    assert KeyExpr(keys.ALL_PLANS).includes(KeyExpr(keys.plan("blue", "cf7")))


def test_keys_of_different_kinds_never_collide_for_valid_names():
    # swarm/*/state and swarm/alive/* meet only at swarm/alive/state: "alive" and "state" are reserved names
    names = ["cf1", "cf2", "default", "red"]
    concrete = {kind: {build(n) for n in names} for kind, build in [
        (keys.ALL_STATES, keys.state), (keys.ALL_SETPOINTS, keys.setpoint), (keys.ALL_ALIVE, keys.alive),
        (keys.ALL_PLANS, lambda n: keys.plan("default", n))]}
    for kind, made in concrete.items():
        for other, other_made in concrete.items():
            if other != kind:
                assert not made & other_made
                assert not any(KeyExpr(other).includes(KeyExpr(k)) for k in made), (kind, other)


@pytest.mark.parametrize("bad", ["", "cf 3", "cf/3", "cf*", "3cf", "alive", "state", "a" * 64, "cf$3"])
def test_names_that_cannot_be_key_chunks_are_refused(bad: str):
    with pytest.raises(ValueError):
        keys.state(bad)


def test_parsers_refuse_keys_of_another_form():
    with pytest.raises(ValueError):
        keys.drone_of_state("swarm/red/cf3/plan")
    with pytest.raises(ValueError):
        keys.owner_of_plan("swarm/cf3/state")
    with pytest.raises(ValueError):
        keys.air(126)


def _published_keys() -> list[str]:
    return [keys.MOCAP_FRAME, keys.state("cf1"), keys.plan("g", "cf1"), keys.setpoint("cf1"), keys.OBSTACLE_TRACKS,
            keys.MISSION_PATTERN, keys.MISSION_PHASE, keys.SIM_CLOCK, keys.RADIO_ACK, keys.SEQUENCER_ACK,
            keys.SIM_TRUTH, keys.air(80), keys.RADIO_STATS, keys.RADIO_CMD, keys.EVENTS, keys.STATUS]


@pytest.mark.parametrize("key", _published_keys())
def test_every_published_key_has_a_qos_and_lockstep_never_drops_data(key: str):
    lockstep, realtime = qos(key, lockstep=True), qos(key, lockstep=False)
    if key not in (keys.STATUS, keys.RADIO_STATS):
        assert lockstep.congestion_control == CongestionControl.BLOCK
    assert set(lockstep.kwargs()) == {"congestion_control", "priority", "express"}
    assert realtime.priority == lockstep.priority


def test_realtime_qos_drops_superseded_streams_and_blocks_protocol_messages():
    assert qos(keys.MOCAP_FRAME, lockstep=False).congestion_control == CongestionControl.DROP
    assert qos(keys.setpoint("cf1"), lockstep=False).congestion_control == CongestionControl.DROP
    for key in (keys.EVENTS, keys.MISSION_PATTERN, keys.RADIO_CMD, keys.SIM_CLOCK):
        assert qos(key, lockstep=False).congestion_control == CongestionControl.BLOCK
    assert qos(keys.RADIO_CMD, lockstep=False).priority == Priority.REAL_TIME
    with pytest.raises(KeyError):
        qos("not/a/bus/key", lockstep=True)


def test_qos_table_templates_do_not_overlap():
    templates = list(TABLE)
    for i, a in enumerate(templates):
        for b in templates[i + 1:]:
            assert not KeyExpr(a).intersects(KeyExpr(b)), (a, b)
