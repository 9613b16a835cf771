"""The sim's pure parts: the lockstep barrier's rule, and the World a mission builds."""

from __future__ import annotations

import pytest

from groundstation.bus import keys
from groundstation.bus.payloads import TickAck
from groundstation.mission import load_mission
from groundstation.simulation import TickBarrier, build_world, mocap_config, tick_steps
from groundstation.tracking import RoomCatalog

RADIO, SEQUENCER = keys.process_alive("radio"), keys.process_alive("sequencer")


def _radio(tick, *drones, commands=0):
    return TickAck(tick=tick, source="radio", drones=drones, commands=commands)


def _sequencer(tick, commands=0):
    return TickAck(tick=tick, source="sequencer", drones=(), commands=commands)


MISSION_DRONES = ("cf1", "cf2", "cf3", "cf4")


def _barrier(*tokens):
    barrier = TickBarrier(MISSION_DRONES)
    for key in (RADIO, *tokens):
        barrier.token(key, True)
    return barrier


def test_a_tick_waits_for_every_live_drone_and_the_sequencer():
    barrier = _barrier(SEQUENCER, keys.alive("cf1"), keys.alive("cf2"))
    barrier.open(0)
    assert not barrier.complete and barrier.missing().drones == ("cf1", "cf2") and barrier.missing().sequencer
    barrier.ack(_radio(0, "cf1"))
    barrier.ack(_sequencer(0))
    assert barrier.missing().drones == ("cf2",) and not barrier.missing().sequencer
    barrier.ack(_radio(1, "cf2"))  # another tick's answer counts for nothing
    assert not barrier.complete and barrier.stale_acks == 1
    barrier.ack(_radio(0, "cf2"))
    assert barrier.complete
    barrier.open(1)  # the next tick starts from nothing
    assert barrier.missing().drones == ("cf1", "cf2")


def test_a_vanished_token_is_not_waited_for_and_a_new_one_only_from_the_next_tick():
    barrier = _barrier(keys.alive("cf1"), keys.alive("cf2"))
    barrier.open(5)
    barrier.token(keys.alive("cf2"), False)
    barrier.token(keys.alive("cf3"), True)  # appears while tick 5 is open: it may have missed sim/clock 5
    assert barrier.missing().drones == ("cf1",)
    barrier.ack(_radio(5, "cf1"))
    assert barrier.complete
    barrier.open(6)
    assert barrier.missing().drones == ("cf1", "cf3")


def test_a_token_for_a_drone_the_mission_does_not_fly_is_never_waited_for():
    barrier = _barrier(keys.alive("cf1"), keys.alive("cf9"))  # cf9: another mission's worker on the same network
    barrier.open(0)
    assert barrier.expected_drones() == {"cf1"}
    barrier.ack(_radio(0, "cf1"))
    assert barrier.complete


def test_what_is_missing_reads_as_json_ready_data():
    barrier = _barrier(SEQUENCER, keys.alive("cf2"))
    barrier.open(1)
    barrier.ack(_sequencer(1, commands=2))
    assert barrier.missing().data() == {"drones": ["cf2"], "sequencer": False, "commands": 2, "radio": True}


def test_without_the_radio_manager_nobody_acknowledges_drones():
    barrier = TickBarrier(MISSION_DRONES)
    barrier.token(keys.alive("cf1"), True)
    barrier.open(0)
    assert barrier.complete and barrier.expected_drones() == frozenset()


def test_the_sequencer_radio_commands_must_be_on_air_before_the_tick_is_done():
    barrier = _barrier(SEQUENCER)
    barrier.open(0)
    barrier.ack(_sequencer(0, commands=2))
    assert barrier.missing().commands == 2
    barrier.ack(_radio(0, commands=1))
    assert barrier.missing().commands == 1 and not barrier.complete
    barrier.ack(_radio(0, commands=1))
    assert barrier.complete
    assert "nothing" == barrier.missing().describe()


def test_missing_reads_as_a_sentence():
    barrier = _barrier(SEQUENCER, keys.alive("cf3"), keys.alive("cf4"))
    barrier.open(2)
    assert barrier.missing().describe() == "the radio for cf3, cf4; the sequencer's ack"
    barrier.ack(_radio(2, "cf4"))
    assert barrier.missing().describe() == "radio acks for cf3; the sequencer's ack"


def test_while_the_radio_lives_every_tick_waits_for_its_ack():
    barrier = _barrier()
    barrier.open(0)
    assert barrier.missing().radio and barrier.missing().describe() == "the radio's ack"
    barrier.ack(_radio(0))  # its poses are on air
    assert barrier.complete


def test_unrelated_liveliness_keys_are_ignored():
    barrier = TickBarrier(MISSION_DRONES)
    barrier.token("gs/workers/w1", True)
    barrier.open(0)
    assert barrier.complete


def test_demo_world_has_every_drone_where_the_mission_puts_it():
    mission = load_mission("mission_files/demo.yaml")
    world = build_world(mission)
    assert list(world.crazyflies) == list(mission.drone_names)
    cf2 = world.crazyflies["cf2"]
    assert cf2.position == pytest.approx(list(mission.robots["cf2"].initial_position))
    assert cf2.radio.address == 0xE7E7E7E702 and world.radio is not None
    assert world.config.physics_hz == 480 and tick_steps(mission) == 48
    assert mocap_config(mission, seed=3).position_noise_std == 0.001 and mocap_config(mission).rate_hz == 120


def test_gate_world_names_its_obstacles_as_the_tracker_does():
    mission = load_mission("mission_files/gate.yaml")
    world = build_world(mission, mock_radio=False)
    catalog = RoomCatalog.from_mission(mission)
    assert set(world.obstacles) == {o.name for o in catalog.obstacles}
    moving = [b.name for b in world.rigid_bodies() if b.name not in world.crazyflies]
    assert moving == ["entry", "exit"] and world.radio is None
    entry = world.obstacles["entry"]
    assert entry.peak_speed == pytest.approx(0.8) and entry.direction == (0.0, 1.0)


def test_gs_sim_refuses_a_mission_without_a_sim_and_bad_process_names(tmp_path):
    from groundstation.errors import InputError
    from groundstation.processes.common import BusOptions
    from groundstation.processes.sim import SimOptions, run

    text = (open("mission_files/demo.yaml").read().replace("sim: true", "sim: false")
            .replace("source: sim", "source: external").replace("mode: lockstep", "mode: realtime"))
    hardware = tmp_path / "hardware.yaml"
    hardware.write_text(text)
    with pytest.raises(InputError, match="drivers.sim: this mission flies real drones"):
        run(SimOptions(str(hardware), BusOptions()))
    with pytest.raises(InputError, match="--wait-for: process 'no such' is not a name the bus can carry"):
        run(SimOptions("mission_files/demo.yaml", BusOptions(), wait_for=("radio", "no such")))


def test_direct_subscribers_see_one_session_s_messages_in_the_order_it_sent_them():
    """The ack-after-air rule: zenoh keeps a session's order on the wire, but zenoh-python runs each subscriber's
    callback in its own thread unless it is direct; the sim's air and ack subscribers are direct."""
    import threading

    from groundstation.bus.payloads import ClockTick
    from groundstation.bus.qos import qos
    from groundstation.bus.session import close_quietly, free_tcp_port, open_session
    from groundstation.bus.subscriber import subscribe

    port = free_tcp_port()
    radio, sim = open_session(listen=[f"tcp/127.0.0.1:{port}"]), open_session(connect=[f"tcp/127.0.0.1:{port}"])
    try:
        seen, lock, n = [], threading.Lock(), 500
        subs = [subscribe(sim, key, kind, lambda k, p: (lock.acquire(), seen.append((k, p.tick)), lock.release()),
                          direct=True) for key, kind in (("sim/air/80", ClockTick), (keys.RADIO_ACK, TickAck))]
        publishers = [radio.declare_publisher(key, **qos(key, lockstep=True).kwargs()) for key in ("sim/air/80", keys.RADIO_ACK)]
        for pub in publishers:
            matched = threading.Event()
            listener = pub.declare_matching_listener(lambda status: status.matching and matched.set())
            assert pub.matching_status.matching or matched.wait(10.0)
            listener.undeclare()
        # matching is not delivery: CI once lost 2 of 500 acks sent right after it (not the last two), so probes
        # (tick -1) go out on each publisher until one arrives, and the ordered run starts after that
        probes = (ClockTick(tick=-1, t_s=0.0, dt_s=0.1), TickAck(tick=-1, source="radio", drones=()))
        for pub, sub, probe in zip(publishers, subs, probes):
            for _ in range(200):
                pub.put(probe.encode())
                if sub.wait_for(lambda c: sum(c["received"].values()) > 0, 0.05):
                    break
            assert sum(sub.received.values()) > 0, "no probe arrived"
        for i in range(n):
            publishers[0].put(ClockTick(tick=i, t_s=0.0, dt_s=0.1).encode())
            publishers[1].put(TickAck(tick=i, source="radio", drones=()).encode())
        expected = [(key, i) for i in range(n) for key in ("sim/air/80", keys.RADIO_ACK)]

        def arrived() -> list[tuple[str, int]]:
            return [s for s in list(seen) if s[1] >= 0]

        assert subs[1].wait_for(lambda c: arrived()[-1:] == expected[-1:], 20.0), (
            f"received {subs[0].received | subs[1].received}, dropped {subs[0].dropped | subs[1].dropped}, "
            f"handler errors {subs[0].handler_errors | subs[1].handler_errors}; "
            f"missing {sorted(set(expected) - set(seen))[:6]}")
        assert arrived() == expected
    finally:
        close_quietly(sim)
        close_quietly(radio)
