"""The radio manager's core: setpoint and command packets, its flight rules, lockstep acks, poses, statistics.

Most tests close the loop in-process: the manager's AirPackets are injected into a sim_backend World built
from the same mission, as `gs sim` does with what it receives on sim/air/<channel>.
"""

from __future__ import annotations

import logging
import socket
from pathlib import Path

import numpy as np
import pytest
from typer.testing import CliRunner

from drivers.crtp import (EmergencyStop, ExternalPosePacked, FullStateSetpoint, GoTo, Land, NotifySetpointsStop,
                          PositionSetpoint, Takeoff, decode)
from drivers.mocap_frame import MocapFrame, RigidBody
from drivers.mock_radio import AirBurst, AirPacket, MockRadioConfig, MockRadioDriver
from groundstation.bus import keys
from groundstation.cli.main import app
from groundstation.errors import InputError
from groundstation.bus.payloads import ClockTick, Event, RadioCommand, RadioStats, Setpoint, TickAck
from groundstation.mission import load_mission, load_mission_text
from groundstation.radio import PositionFold, RadioManager, RadioManagerConfig
from groundstation.radio.manager import LINK_ERROR_EVERY_S, Outbox, RadioClock
from groundstation.radio.latency import StageSamples
from groundstation.simulation import build_world
from sim_backend.crazyflie import CrazyflieConfig, VirtualCrazyflie
from sim_backend.world import World

DEMO = "mission_files/demo.yaml"
DT = 0.1


def _setpoint(drone, tick, position, frame_stamp=None, velocity=(0, 0, 0), acceleration=(0, 0, 0)):
    t = tick * DT
    return Setpoint(drone=drone, cycle=tick, tick=tick, stamp_s=t, frame_id=12 * tick,
                    frame_stamp_s=t if frame_stamp is None else frame_stamp, position=position,
                    velocity=velocity, acceleration=acceleration, yaw=0.0)


def _air(outbox: Outbox) -> list[AirPacket]:
    return [packet for key, data in outbox.messages if key.startswith("sim/air/")
            for packet in AirBurst.decode(data).packets]


def _of(outbox: Outbox, key: str, payload_type):
    return [payload_type.decode(data) for k, data in outbox.messages if k == key]


class Loop:
    """Manager and world in lockstep, the way gs radio and gs sim run them over the bus."""

    def __init__(self, mission_path=DEMO, **config):
        self.mission = load_mission(mission_path)
        self.manager = RadioManager(self.mission, RadioManagerConfig(lockstep=True, **{"pose_hz": 0.0, **config}))
        self.world = build_world(self.mission)
        self.tick = 0

    def deliver(self, outbox: Outbox) -> Outbox:
        for packet in _air(outbox):
            assert self.world.radio.inject(packet)
        return outbox

    def open_tick(self) -> Outbox:
        return self.deliver(self.manager.on_tick(ClockTick(tick=self.tick, t_s=self.world.time, dt_s=DT)))

    def step(self) -> None:
        self.world.run_for(DT)
        self.tick += 1


def test_setpoints_are_held_back_until_the_takeoff_is_over_then_fly_the_drone():
    loop = Loop()
    target = [0.5, 0.3, 1.2]
    loop.open_tick()
    held = loop.manager.on_setpoint("cf1", _setpoint("cf1", 0, target))
    assert _of(held, keys.RADIO_ACK, TickAck) == [TickAck(tick=0, source="radio", drones=("cf1",))] and not _air(held)
    takeoff = loop.deliver(loop.manager.on_command(RadioCommand(action="takeoff", drones=(), stamp_s=0.0, tick=0)))
    air = _air(takeoff)
    assert len(air) == 3 * 6  # broadcast, repeated 3 times, one delivery per drone on the channel
    assert {type(decode(a.raw)) for a in air} == {Takeoff} and decode(air[0].raw).height_m == 1.0
    assert takeoff.messages[-1] == (keys.RADIO_ACK, TickAck(tick=0, source="radio", drones=(), commands=1).encode())
    forwarded_at = None
    while loop.tick < 45:
        loop.step()
        loop.open_tick()
        out = loop.deliver(loop.manager.on_setpoint("cf1", _setpoint("cf1", loop.tick, target)))
        if _air(out) and forwarded_at is None:
            forwarded_at = loop.tick
            (packet,) = _air(out)
            assert out.messages[-1][0] == keys.RADIO_ACK  # the ack follows the air packet it covers
            sp = decode(packet.raw)
            assert isinstance(sp, FullStateSetpoint) and sp.position == pytest.approx(target, abs=1e-3)
            assert loop.tick * DT + 0.001 < packet.arrival < loop.tick * DT + 0.006  # air time + 2 ms +- jitter
    assert forwarded_at == 20  # takeoff duration 2.0 s at 10 Hz
    assert loop.world.crazyflies["cf1"].position == pytest.approx(target, abs=0.02)
    assert loop.world.crazyflies["cf1"].status == "streaming"
    assert loop.world.crazyflies["cf2"].status == "hovering"  # took off, streams nothing


def test_land_takes_over_from_streaming_and_grounds_the_drone():
    loop = Loop()
    loop.open_tick()
    loop.deliver(loop.manager.on_command(RadioCommand(action="takeoff", drones=("cf2",), stamp_s=0.0, tick=0,
                                                      duration_s=1.0)))
    for _ in range(15):
        loop.step()
        loop.open_tick()
        loop.deliver(loop.manager.on_setpoint("cf2", _setpoint("cf2", loop.tick, [0.6, 1.0, 1.0])))
    land = loop.deliver(loop.manager.on_command(RadioCommand(action="land", drones=("cf2",), stamp_s=1.5,
                                                             tick=loop.tick)))
    assert [type(decode(a.raw)) for a in _air(land)] == [NotifySetpointsStop, Land]  # unicast, release first
    for _ in range(35):
        loop.step()
        loop.open_tick()
        out = loop.manager.on_setpoint("cf2", _setpoint("cf2", loop.tick, [0.6, 1.0, 1.0]))
        assert not _air(out) and _of(out, keys.RADIO_ACK, TickAck)  # held back, still answered
    cf2 = loop.world.crazyflies["cf2"]
    assert cf2.position[2] == pytest.approx(0.0, abs=1e-6) and cf2.status == "idle"


def test_emergency_sends_both_wire_forms_and_an_event():
    loop = Loop()
    loop.open_tick()
    out = loop.manager.on_command(RadioCommand(action="emergency", drones=("cf3",), stamp_s=0.0))
    assert [decode(a.raw) for a in _air(out)] == [EmergencyStop("supervisor"), EmergencyStop("localization")]
    (event,) = _of(out, keys.EVENTS, Event)
    assert event.kind == "emergency" and event.data == {"drones": ["cf3"]}
    assert not _of(out, keys.RADIO_ACK, TickAck)  # an untagged command is not part of a tick


def test_go_to_flies_a_named_drone_and_refuses_a_goal_for_everyone():
    loop = Loop()
    loop.open_tick()
    loop.deliver(loop.manager.on_command(RadioCommand(action="takeoff", drones=("cf4",), stamp_s=0, duration_s=1.0)))
    loop.step()
    loop.manager.on_frame(MocapFrame(0, 0.1, (RigidBody("cf4", (-1.2, 0.0, 0.3), (0.0, 0.0, 0.0, 1.0)),)))
    out = loop.deliver(loop.manager.on_command(RadioCommand(action="go_to", drones=("cf4",), stamp_s=0.1,
                                                            position=[-1.2, 1.0, 0.3])))
    notify, goto = (decode(a.raw) for a in _air(out))
    assert isinstance(notify, NotifySetpointsStop) and isinstance(goto, GoTo)
    assert goto.duration_s == pytest.approx(2.0)  # 1 m at GO_TO_SPEED 0.5 m/s
    loop.open_tick()
    refused = loop.manager.on_command(RadioCommand(action="go_to", drones=(), stamp_s=0.1, position=[0, 0, 1], tick=1))
    assert not _air(refused) and _of(refused, keys.RADIO_ACK, TickAck)[0].commands == 1 and loop.manager.bad == 1


def test_high_level_goals_outside_the_arena_are_held_at_its_edge():
    loop = Loop()  # demo.yaml: x, y -2..2 m, z 0..2 m
    loop.open_tick()
    takeoff = loop.deliver(loop.manager.on_command(RadioCommand(action="takeoff", drones=("cf4",), stamp_s=0,
                                                                height=3.5, duration_s=1.0)))
    (lift,) = (decode(a.raw) for a in _air(takeoff))
    assert isinstance(lift, Takeoff) and lift.height_m == pytest.approx(2.0, abs=1e-3)
    out = loop.manager.on_command(RadioCommand(action="go_to", drones=("cf4",), stamp_s=0.1, position=[-5.0, 1.0, 1.0]))
    goto = next(p for p in (decode(a.raw) for a in _air(out)) if isinstance(p, GoTo))
    assert (goto.x, goto.y, goto.z) == pytest.approx((-2.0, 1.0, 1.0), abs=1e-3)


def test_a_lockstep_tick_goes_on_air_in_mission_order_once_every_expected_drone_answered():
    loop = Loop(require_takeoff=False)
    for d in ("cf1", "cf2", "cf3"):
        loop.manager.on_token(d, True)
    early = loop.manager.on_setpoint("cf2", _setpoint("cf2", 0, [0.6, 1.0, 1.0]))  # before the sim opened tick 0
    assert not early
    assert not loop.open_tick().messages  # opened, but cf1 and cf3 have not answered
    assert not loop.manager.on_setpoint("cf3", _setpoint("cf3", 0, [-0.6, 1.0, 1.0]))
    loop.manager.on_token("cf4", True)  # appears while tick 0 is open: waited for from tick 1
    out = loop.manager.on_setpoint("cf1", _setpoint("cf1", 0, [1.2, 0.0, 1.0]))
    assert [decode(a.raw).position[0] for a in _air(out)] == pytest.approx([1.2, 0.6, -0.6], abs=1e-3)  # cf1, cf2, cf3
    assert [a.arrival for a in _air(out)] == sorted(a.arrival for a in _air(out))
    assert _of(out, keys.RADIO_ACK, TickAck) == [TickAck(tick=0, source="radio", drones=("cf1", "cf2", "cf3"))]
    assert out.messages[-1][0] == keys.RADIO_ACK
    late = loop.manager.on_setpoint("cf4", _setpoint("cf4", 0, [-1.2, 0.0, 1.0]))  # after its tick went out: at once
    assert len(_air(late)) == 1 and _of(late, keys.RADIO_ACK, TickAck)[0].drones == ("cf4",)
    loop.step()
    loop.open_tick()
    for d in ("cf1", "cf2", "cf3"):
        assert not loop.manager.on_setpoint(d, _setpoint(d, 1, [0, 0, 1]))  # cf4 is expected now
    out = loop.manager.on_token("cf4", False)  # its worker died: no more waiting
    assert _of(out, keys.RADIO_ACK, TickAck)[0].drones == ("cf1", "cf2", "cf3")


def test_a_tick_waits_for_the_sequencer_and_puts_its_commands_first():
    loop = Loop(require_takeoff=False)
    loop.manager.on_sequencer(True)
    loop.manager.on_token("cf1", True)
    loop.open_tick()
    assert not loop.manager.on_setpoint("cf1", _setpoint("cf1", 0, [1.2, 0.0, 1.0]))
    assert not loop.manager.on_sequencer_ack(TickAck(tick=0, source="sequencer", drones=(), commands=1))
    out = loop.manager.on_command(RadioCommand(action="land", drones=("cf2",), stamp_s=0.0, tick=0))
    kinds = [type(decode(a.raw)) for a in _air(out)]
    assert kinds == [NotifySetpointsStop, Land, FullStateSetpoint]  # the tick's command, then its setpoints
    assert _of(out, keys.RADIO_ACK, TickAck) == [TickAck(tick=0, source="radio", drones=("cf1",), commands=1)]
    loop.step()
    loop.open_tick()
    assert not loop.manager.on_setpoint("cf1", _setpoint("cf1", 1, [1.2, 0.0, 1.0]))
    assert _of(loop.manager.on_sequencer(False), keys.RADIO_ACK, TickAck)  # the sequencer is gone: no more waiting


def test_a_tick_missing_a_drone_goes_out_after_tick_wait_s_of_wall_time():
    mission = load_mission(DEMO)
    wall = [0.0]
    manager = RadioManager(mission, RadioManagerConfig(lockstep=True, pose_hz=0.0, tick_wait_s=5.0,
                                                       require_takeoff=False), wall=lambda: wall[0])
    manager.on_token("cf1", True)
    manager.on_token("cf2", True)
    manager.on_tick(ClockTick(tick=0, t_s=0.0, dt_s=DT))
    manager.on_setpoint("cf1", _setpoint("cf1", 0, [1.2, 0, 1]))
    wall[0] = 4.9
    assert not manager.poll().messages
    wall[0] = 5.0
    out = manager.poll()
    assert _of(out, keys.RADIO_ACK, TickAck) == [TickAck(tick=0, source="radio", drones=("cf1",))]
    (event,) = _of(out, keys.EVENTS, Event)  # the canonical order is broken from here: said where the summary sees it
    assert event.kind == "tick_timeout" and event.source == "radio" and event.stamp_s == 0.0
    assert event.message == "tick 0: the radio sends its traffic without cf2 after 5.0 s"
    assert event.data == {"tick": 0, "waited_s": 5.0, "drones": ["cf2"], "sequencer": False}


def test_tick_0_waits_start_wait_s_longer_for_the_sequencer_which_holds_it_for_the_takeoff():
    mission = load_mission(DEMO)
    wall = [0.0]
    manager = RadioManager(mission, RadioManagerConfig(lockstep=True, pose_hz=0.0, tick_wait_s=5.0, start_wait_s=60.0,
                                                       require_takeoff=False), wall=lambda: wall[0])
    manager.on_sequencer(True)
    manager.on_tick(ClockTick(tick=0, t_s=0.0, dt_s=DT))
    wall[0] = 64.9
    assert not manager.poll().messages
    wall[0] = 65.0
    assert _of(manager.poll(), keys.RADIO_ACK, TickAck) == [TickAck(tick=0, source="radio", drones=())]
    manager.on_tick(ClockTick(tick=1, t_s=DT, dt_s=DT))
    wall[0] = 69.9
    assert not manager.poll().messages
    wall[0] = 70.0  # the other ticks: tick_wait_s
    assert _of(manager.poll(), keys.RADIO_ACK, TickAck) == [TickAck(tick=1, source="radio", drones=())]


def test_wrong_or_unencodable_setpoints_are_counted():
    loop = Loop(require_takeoff=False)
    loop.open_tick()
    impostor = loop.manager.on_setpoint("cf1", _setpoint("cf2", 0, [0, 0, 1]))
    assert not impostor.messages  # not the key's drone: not trusted, not acknowledged
    stranger = loop.manager.on_setpoint("cf9", _setpoint("cf9", 0, [0, 0, 1]))
    assert not stranger.messages
    assert loop.manager.bad == 2


def test_beyond_the_int16_range_setpoints_and_poses_go_out_as_floats(tmp_path):
    """|x| > 32.767 m does not fit the full-state setpoint or the packed pose: the float packets carry it, the
    setpoint's feedforward folded into its position."""
    outdoor = tmp_path / "outdoor.yaml"  # an arena that reaches past the int16 range
    outdoor.write_text(Path(DEMO).read_text().replace("size: [4.0, 4.0]", "size: [100.0, 100.0]"))
    loop = Loop(outdoor, require_takeoff=False, pose_hz=25.0)
    far = RigidBody("cf1", (40.0, 0.5, 1.0), (0.0, 0.0, 0.0, 1.0))
    near = RigidBody("cf2", (1.0, 0.5, 1.0), (0.0, 0.0, 0.0, 1.0))
    loop.manager.on_frame(MocapFrame(0, 0.0, (far, near)))
    poses = [decode(a.raw) for a in _air(loop.open_tick())]
    assert {(type(p).__name__, round(getattr(p, "x", 0.0), 3)) for p in poses} == {
        ("ExternalPose", 40.0), ("ExternalPosePacked", 0.0)}
    moving = _setpoint("cf1", 0, [40.0, 0.5, 1.0], velocity=[1.0, -0.4, 0.0], acceleration=[0.6, 0.0, 0.0])
    (packet,) = {decode(a.raw) for a in _air(loop.manager.on_setpoint("cf1", moving))}
    assert isinstance(packet, PositionSetpoint)
    assert (packet.x, packet.y, packet.z) == pytest.approx((40.0 + 0.75 + 0.1, 0.5 - 0.3, 1.0), abs=1e-5)
    assert loop.manager.bad == 0


URI = "radio://0/80/2M/E7E7E7E701"


def _fly(config: CrazyflieConfig, packet_at) -> tuple[list[float], list[float]]:
    """Positions of a virtual Crazyflie streamed packet_at(t) every 20 ms for 4 s, and of the reference."""
    world = World(radio=MockRadioConfig(seed=0))
    cf = world.add_crazyflie(VirtualCrazyflie("cf1", (0.0, 1.0, 1.0), uri=URI, config=config))
    link = MockRadioDriver(world.radio).connect(URI)
    for step in range(200):
        link.send(packet_at(0.02 * step).encode())
        world.run_for(0.02)
    return list(cf.position), _reference(0.02 * 200)[0]


def _reference(t: float):
    """A circle of 1 m at 0.8 rad/s: the velocity and the acceleration feedforward both matter."""
    w = 0.8
    return ([np.sin(w * t), np.cos(w * t), 1.0], [w * np.cos(w * t), -w * np.sin(w * t), 0.0],
            [-w * w * np.sin(w * t), -w * w * np.cos(w * t), 0.0])


def test_the_folded_position_setpoint_flies_the_virtual_firmware_like_the_full_state_one():
    config = CrazyflieConfig()
    fold = RadioManagerConfig(lockstep=True).fallback_lead
    # the defaults are this firmware's PD law: kd / kp and 1 / kp
    assert fold == PositionFold(config.velocity_gain / config.position_gain, 1.0 / config.position_gain)

    def full(t):
        p, v, a = _reference(t)
        return FullStateSetpoint(tuple(p), tuple(v), tuple(a), (0.0, 0.0, 0.0, 1.0), 0.0, 0.0, 0.0)

    def folded(t, lead=fold):
        p, v, a = _reference(t)
        return PositionSetpoint(*lead.position(tuple(p), tuple(v), tuple(a)), yaw_deg=0.0)

    by_full, ref = _fly(config, full)
    by_folded, _ = _fly(config, folded)
    by_position_only, _ = _fly(config, lambda t: folded(t, PositionFold(0.0, 0.0)))
    assert np.linalg.norm(np.subtract(by_full, ref)) < 0.03
    assert np.linalg.norm(np.subtract(by_folded, by_full)) < 0.005  # mm rounding of the full-state packet
    assert np.linalg.norm(np.subtract(by_position_only, ref)) > 0.3  # what the fold removes


def test_latency_and_link_statistics():
    loop = Loop(require_takeoff=False, stats_period_s=0.6)
    for _ in range(6):
        assert not _of(loop.open_tick(), keys.RADIO_STATS, RadioStats)
        t = loop.world.time
        loop.deliver(loop.manager.on_setpoint("cf1", _setpoint("cf1", loop.tick, [1.2, 0, 0.5], frame_stamp=t - 0.010)))
        assert not loop.manager.poll(dropped_payloads=4)  # lockstep: not when the process idles, on the tick grid
        loop.step()
    (stats,) = _of(loop.open_tick(), keys.RADIO_STATS, RadioStats)  # tick 6 closes the window of ticks 0-5
    assert stats.radio == "radio://0/80/2M" and stats.window_s == pytest.approx(0.6) and stats.dropped_payloads == 4
    cf1 = next(link for link in stats.links if link.drone == "cf1")
    assert (cf1.sent, cf1.acked, cf1.ack_rate, cf1.setpoints) == (6, 6, 1.0, 6)
    assert 1.0 < cf1.latency_ms_mean < 5.0  # 1 ms air time + 2 ms latency +- jitter
    assert cf1.frame_latency_ms_p50 == pytest.approx(cf1.latency_ms_mean + 10.0, abs=1.0)
    assert stats.run_frame_latency_ms_p50 == pytest.approx(cf1.frame_latency_ms_p50)
    assert stats.packets_per_s == pytest.approx(6 / 0.6) and stats.budget_used == pytest.approx(10 / 1000)
    idle = next(link for link in stats.links if link.drone == "cf2")
    assert idle.sent == 0 and idle.ack_rate is None and idle.frame_latency_ms_p50 is None
    assert stats.run_stages == ()  # lockstep setpoints carry no planning time: the latency is not split


def test_a_setpoint_outside_the_arena_is_held_at_its_edge_with_one_event_per_excursion():
    loop = Loop(require_takeoff=False, stats_period_s=0.5)
    loop.open_tick()  # demo.yaml: x, y -2..2 m, z 0..2 m
    events = []
    # out through the +x wall and the ceiling, still speeding outwards (and sideways, which the fence keeps)
    for k, (x, z) in enumerate(((1.9, 1.0), (2.5, 2.4), (3.0, 1.0), (1.5, 1.0), (2.6, 1.0))):
        out = loop.deliver(loop.manager.on_setpoint("cf1", _setpoint(
            "cf1", loop.tick, [x, 0.2, z], velocity=[0.8, 0.3, 0.5], acceleration=[0.4, -0.1, 0.2])))
        (packet,) = {decode(a.raw) for a in _air(out)}
        events += _of(out, keys.EVENTS, Event)
        outside_x, outside_z = x > 2.0, z > 2.0
        assert packet.position == pytest.approx((min(x, 2.0), 0.2, min(z, 2.0)), abs=1e-3)
        assert packet.velocity == pytest.approx((0.0 if outside_x else 0.8, 0.3, 0.0 if outside_z else 0.5), abs=1e-3)
        assert packet.acceleration == pytest.approx((0.0 if outside_x else 0.4, -0.1, 0.0 if outside_z else 0.2),
                                                    abs=1e-3)
        loop.step()
        if k < 4:
            loop.open_tick()
    assert [(e.kind, e.source, e.drone, e.data["outside_m"]) for e in events] == [
        ("geofence", "radio", "cf1", pytest.approx(np.hypot(0.5, 0.4), abs=1e-3)),  # the first excursion
        ("geofence", "radio", "cf1", pytest.approx(0.6, abs=1e-3))]  # back in at 1.5 m, then out again
    (stats,) = _of(loop.open_tick(), keys.RADIO_STATS, RadioStats)
    cf1 = next(link for link in stats.links if link.drone == "cf1")
    assert (cf1.setpoints, cf1.fenced) == (5, 3)


def test_realtime_latency_is_split_into_tracking_planning_and_delivery_with_the_planning_cpu():
    wall, unix = [50.0], [1000.0]
    manager = RadioManager(load_mission(DEMO), RadioManagerConfig(lockstep=False, require_takeoff=False),
                           wall=lambda: wall[0], unix=lambda: unix[0])
    manager.on_frame(MocapFrame(60, 5.0, ()))  # the sim's clock reads 5.0 now
    assert not manager.poll()  # the first stats window opens
    for k in range(3):
        wall[0] += 0.030
        unix[0] += 0.030  # 30 ms after the frame the setpoint reaches the radio manager
        sp = Setpoint(drone="cf1", cycle=1, tick=None, stamp_s=unix[0] - 0.018, frame_id=60,
                      frame_stamp_s=manager.clock.now() - 0.030, position=[0, 0, 0.5], velocity=[0, 0, 0],
                      acceleration=[0, 0, 0], yaw=0.0, planning_ms=9.0,  # states read 12 ms after the frame
                      planning_cpu_ms=4.0 + k)  # computing 4-6 ms of the 9
        manager.on_setpoint("cf1", sp)
    (tracking, planning, delivery) = manager.run_stages.stages()
    p50, _ = manager.run_frame_latency.percentiles()
    assert (tracking.stage, planning.stage, delivery.stage) == ("tracking", "planning", "delivery")
    assert tracking.p50_ms == pytest.approx(12.0) and planning.p50_ms == pytest.approx(9.0)
    assert (planning.cpu_p50_ms, planning.cpu_p95_ms) == (pytest.approx(5.0), pytest.approx(5.9))
    assert tracking.cpu_p50_ms is None and delivery.cpu_p95_ms is None  # the CPU figures are planning's
    # delivery: the 9 ms from the setpoint to this process, then the mock's air time and latency (about 3 ms)
    assert delivery.p50_ms == pytest.approx(p50 - 21.0) and 1.0 < delivery.p50_ms - 9.0 < 6.0
    wall[0] += 1.0
    radios = _of(manager.poll(), keys.RADIO_STATS, RadioStats)  # one per radio, each with the run's stages
    assert radios and all(stats.run_stages == (tracking, planning, delivery) for stats in radios)


def test_poses_go_out_packed_on_the_broadcast_address_at_each_tick():
    loop = Loop(pose_hz=25.0)
    bodies = tuple(RigidBody(name, tuple(cf.position), (0.0, 0.0, 0.0, 1.0)) for name, cf in loop.world.crazyflies.items())
    assert not loop.manager.on_frame(MocapFrame(0, 0.0, bodies))  # lockstep: poses travel with the tick
    opened = loop.open_tick()
    air = _air(opened)
    assert opened.messages[-1] == (keys.RADIO_ACK, TickAck(tick=0, source="radio", drones=()).encode())  # poses first
    packets = [decode(a.raw) for a in air]
    assert all(isinstance(p, ExternalPosePacked) and len(p.poses) == 2 for p in packets)
    assert len(air) == 3 * 6  # 3 packets of 2 poses, each heard by the 6 drones
    loop.step()
    cf5 = loop.world.crazyflies["cf5"]
    assert cf5.estimate is not None and cf5.estimate.position == pytest.approx(cf5.position, abs=1e-3)
    assert len(cf5.peers) == 5


def test_an_outbox_sends_a_channels_packets_as_one_burst_that_nothing_put_later_overtakes():
    out = Outbox()
    a80, b90, c80, d80 = (AirPacket(ch, "2M", 0xE7E7E7E701, 0.0, bytes([0x7C, i]))
                          for i, ch in enumerate((80, 90, 80, 80)))
    for packet in (a80, b90, c80):
        out.air(packet)
    out.put(keys.RADIO_ACK, TickAck(tick=1, source="radio", drones=()))
    out.air(d80)  # after the ack: a burst of its own, behind it
    messages = out.messages
    assert [key for key, _ in messages] == ["sim/air/80", "sim/air/90", "radio/ack", "sim/air/80"]
    assert AirBurst.decode(messages[0][1]).packets == (a80, c80)
    assert AirBurst.decode(messages[1][1]).packets == (b90,)
    assert AirBurst.decode(messages[3][1]).packets == (d80,)


def test_pose_broadcasts_reach_the_sim_in_a_burst_per_channel():
    mission = load_mission("mission_files/aero.yaml")
    manager = RadioManager(mission, RadioManagerConfig(lockstep=False, require_takeoff=False, pose_hz=25.0))
    frame = MocapFrame(frame=1, timestamp=0.0, bodies=tuple(
        RigidBody(r.name, tuple(r.initial_position), (0.0, 0.0, 0.0, 1.0)) for r in mission.drones))
    messages = manager.on_frame(frame).messages
    assert sorted(key for key, _ in messages) == ["sim/air/100", "sim/air/80", "sim/air/90"]
    assert all(len(AirBurst.decode(data).packets) > 1 for _, data in messages)
    manager.close()


def test_a_drone_whose_setpoints_stop_raises_one_watchdog_warning():
    loop = Loop(require_takeoff=False)
    loop.open_tick()
    loop.manager.on_setpoint("cf6", _setpoint("cf6", 0, [0.6, -1.0, 1.0]))
    events = []
    for _ in range(10):
        loop.step()
        events += _of(loop.open_tick(), keys.EVENTS, Event)
    assert [(e.kind, e.drone, e.stamp_s) for e in events] == [("watchdog", "cf6", pytest.approx(0.5))]


def test_realtime_clock_follows_the_newest_sim_time_and_never_runs_backwards():
    wall = [100.0]
    clock = RadioClock(lockstep=False, tick_dt_s=DT, wall=lambda: wall[0])
    assert clock.now() == 0.0  # nothing heard yet
    clock.on_frame(2.0)
    wall[0] += 0.05
    assert clock.now() == pytest.approx(2.05)
    clock.on_frame(1.9)  # an older frame arriving late changes nothing
    assert clock.now() == pytest.approx(2.05)
    wall[0] += 0.05
    clock.on_frame(2.02)  # the sim fell behind wall time: hold (never answer less than 2.05) until it catches up
    assert clock.now() == pytest.approx(2.05)
    wall[0] += 0.2
    assert clock.now() == pytest.approx(2.22)
    locked = RadioClock(lockstep=True, tick_dt_s=DT)
    locked.on_tick(ClockTick(tick=7, t_s=0.7, dt_s=DT))
    assert locked.now() == 0.7 and locked.tick_time(7) == 0.7 and locked.tick_time(9) == pytest.approx(0.9)


def _free_udp_base(count: int) -> int:
    """A base port with `count` free UDP ports after it (checked now)."""
    for base in range(23000, 40000, 97):
        socks = []
        try:
            for i in range(count):
                s = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
                socks.append(s)
                s.bind(("127.0.0.1", base + i))
            return base
        except OSError:
            continue
        finally:
            for s in socks:
                s.close()
    raise RuntimeError("no free UDP ports")


def test_cflib_driver_flies_the_sim_over_udp():
    pytest.importorskip("cflib")
    from sim_backend.realtime import RealTimeLoop
    from sim_backend.udp_link import CrtpUdpServer

    base = _free_udp_base(6)
    text = open(DEMO).read().replace("radio: {driver: mock}", f"radio: {{driver: cflib}}\n  udp_base_port: {base}")
    mission = load_mission_text(text, "demo-cflib.yaml")
    manager = RadioManager(mission, RadioManagerConfig(lockstep=False))
    world = build_world(mission, mock_radio=False)
    server = CrtpUdpServer(base_port=base)
    try:
        for cf in world.crazyflies.values():
            server.add(cf)
        server.start()
        assert [d.uri for d in manager.drones.values()] == [f"udp://127.0.0.1:{base + i}" for i in range(6)]
        with RealTimeLoop(world) as rt:
            manager.on_command(RadioCommand(action="takeoff", drones=(), stamp_s=0.0, height=0.5, duration_s=0.5))
            assert rt.wait_until(lambda w: all(cf.position[2] > 0.45 for cf in w.crazyflies.values()), timeout=10.0)
        (stats,) = manager.stats(1.0, 1.0, 0)
        assert stats.radio == "udp://127.0.0.1" and stats.budget_used == 0.0
        assert all(link.sent == 1 and link.acked is None and link.latency_ms_mean is None for link in stats.links)
    finally:
        manager.close()
        server.close()
    assert np.isfinite([cf.position for cf in world.crazyflies.values()]).all()


@pytest.mark.parametrize("lead", [["-1", "0"], ["0.5", "nan"]])
def test_a_bad_fallback_lead_is_refused_naming_the_option_before_anything_starts(lead):
    result = CliRunner().invoke(app, ["radio", DEMO, "--fallback-lead", *lead])
    # main() prints an InputError as one line and exits 2
    assert isinstance(result.exception, InputError) and result.exception.where.startswith("--fallback-lead ")


def test_the_planning_cpu_is_left_out_once_a_setpoint_came_without_it():
    """A worker of an older checkout sends no planning_cpu_ms: percentiles over some of the setpoints would not
    describe the same cycles as the stage's, so the stage then has none."""
    samples = StageSamples()
    samples.add(10.0, 20.0, 5.0, planning_cpu_ms=8.0)
    (_, planning, _) = samples.stages()
    assert (planning.cpu_p50_ms, planning.cpu_p95_ms) == (8.0, 8.0)
    samples.add(10.0, 30.0, 5.0)
    (_, planning, _) = samples.stages()
    assert planning.p50_ms == 25.0 and planning.cpu_p50_ms is None and planning.figures() == {"p50": 25.0, "p95": 29.5}


def test_a_setpoint_stamped_on_another_clock_is_flown_but_not_counted_as_a_latency():
    """A frame stamp in Unix time (1.8e9 s) against the sim's clock: -1.8e12 ms broke the statistics payload."""
    loop = Loop(require_takeoff=False, stats_period_s=0.2)
    for _ in range(2):
        loop.open_tick()
        out = loop.deliver(loop.manager.on_setpoint("cf1", _setpoint("cf1", loop.tick, [1.2, 0, 0.5],
                                                                      frame_stamp=1.798e9)))
        assert any(isinstance(decode(a.raw), FullStateSetpoint) for a in _air(out))  # flown all the same
        loop.step()
    (stats,) = _of(loop.open_tick(), keys.RADIO_STATS, RadioStats)
    cf1 = next(link for link in stats.links if link.drone == "cf1")
    assert cf1.setpoints == 2 and cf1.frame_latency_ms_p50 is None and stats.run_frame_latency_ms_p95 is None


def test_a_takeoff_in_an_arena_away_from_the_origin_is_not_taken_for_a_goal_outside_it(caplog):
    mission = load_mission_text("""\
name: offset
arena: {bounds: [10.0, 10.0, 14.0, 14.0], ceiling: 2.0}
robots:
  cf1: {uri: radio://0/80/2M/E7E7E7E701, initial_position: [11.0, 11.0, 0.0]}
phases:
  - {name: one, pattern: circle, centre: [12.0, 12.0]}
""")
    manager = RadioManager(mission, RadioManagerConfig(lockstep=False))
    out = manager.on_command(RadioCommand(action="takeoff", drones=("cf1",), stamp_s=0.0, height=1.0))
    (lift,) = (decode(a.raw) for a in _air(out))
    assert isinstance(lift, Takeoff) and lift.height_m == pytest.approx(1.0, abs=1e-3)
    assert "outside the arena" not in caplog.text


def test_a_drone_silent_for_land_after_silence_s_is_landed_by_the_radio_manager_once(tmp_path):
    """A real Crazyflie stops its motors 2 s after its last setpoint: the manager lands it first."""
    path = tmp_path / "silence.yaml"
    path.write_text(Path(DEMO).read_text().replace("radio: {driver: mock}",
                                                   "radio: {driver: mock, land_after_silence_s: 1.0}"))
    loop = Loop(path, require_takeoff=False)
    loop.open_tick()
    loop.manager.on_setpoint("cf6", _setpoint("cf6", 0, [0.6, -1.0, 1.0]))
    events, lands = [], []
    for _ in range(15):
        loop.step()
        out = loop.open_tick()
        events += _of(out, keys.EVENTS, Event)
        lands += [(a.address, decode(a.raw)) for a in _air(out) if isinstance(decode(a.raw), Land)]
    assert [(e.kind, e.drone, e.stamp_s) for e in events] == [("watchdog", "cf6", pytest.approx(0.5)),
                                                              ("land", "cf6", pytest.approx(1.0))]
    assert events[1].data["silent_s"] == pytest.approx(1.0)
    assert [address for address, _ in lands] == [loop.manager.drones["cf6"].radio.address]
    assert lands[0][1].height_m == loop.mission.arena.floor and lands[0][1].duration_s == 2.0
    assert loop.world.crazyflies["cf6"].status == "idle"  # down at 1.5 s: the sim's own watchdog holds it to 2 s
    # a planner that resumes does not lift it out of the land, even without require_takeoff (a Crazyflie's
    # low-level setpoints take over from its high-level land)
    loop.manager.on_setpoint("cf6", _setpoint("cf6", loop.tick, [0.6, -1.0, 1.0]))
    loop.step()
    out = loop.open_tick()
    assert not [a for a in _air(out) if isinstance(decode(a.raw), FullStateSetpoint)]
    assert loop.manager.drones["cf6"].window.suppressed == 1 and not _of(out, keys.EVENTS, Event)


def test_in_realtime_the_silence_land_comes_from_the_idle_turn_when_no_frame_comes(tmp_path):
    """Real drones have no sim clock: when the mocap bridge stops with a planner, only the idle turn is left."""
    path = tmp_path / "silence.yaml"
    path.write_text(Path(DEMO).read_text().replace("radio: {driver: mock}",
                                                   "radio: {driver: mock, land_after_silence_s: 1.0}"))
    wall = [0.0]
    manager = RadioManager(load_mission(path), RadioManagerConfig(lockstep=False, require_takeoff=False),
                           wall=lambda: wall[0])
    manager.on_frame(MocapFrame(0, 0.0, ()))
    manager.on_setpoint("cf2", _setpoint("cf2", 0, [0.0, 0.0, 1.0]))
    wall[0] = 0.6
    assert [e.kind for e in _of(manager.poll(), keys.EVENTS, Event)] == ["watchdog"]
    wall[0] = 1.05
    out = manager.poll()
    assert [(e.kind, e.drone) for e in _of(out, keys.EVENTS, Event)] == [("land", "cf2")]
    assert any(isinstance(decode(a.raw), Land) for a in _air(out))
    manager.close()


def test_a_realtime_stamp_far_ahead_of_the_radios_clock_is_not_taken():
    """A bogus tick at 1e12 s held the clock there for good: every silence negative, every stats stamp refused."""
    wall = [100.0]
    manager = RadioManager(load_mission(DEMO), RadioManagerConfig(lockstep=False), wall=lambda: wall[0])
    manager.on_frame(MocapFrame(0, 5.0, ()))
    wall[0] += 0.5
    manager.on_tick(ClockTick(tick=9, t_s=1e12, dt_s=DT))
    manager.on_frame(MocapFrame(1, 9e11, ()))
    assert manager.clock.now() == pytest.approx(5.5) and manager.bad == 2
    manager.on_frame(MocapFrame(2, 5.9, ()))  # within the leap bound: taken
    assert manager.clock.now() == pytest.approx(5.9)
    manager.close()


class _FailingLink:
    """A cflib-like link whose drone stopped acknowledging: refuses what its queue cannot take, counts errors."""

    def __init__(self, uri: str) -> None:
        self.uri = uri
        self.take = True
        self.errors = 0
        self.last_error: str | None = None

    def send(self, packet) -> bool:
        return self.take

    def stats(self):
        from drivers.link import LinkStats as DriverLinkStats
        return DriverLinkStats(self.uri, 0, None, None, 0, None, None, errors=self.errors, last_error=self.last_error)

    def close(self) -> None:
        pass


class _FailingDriver:
    def __init__(self) -> None:
        self.links: dict[str, _FailingLink] = {}

    def connect(self, uri: str) -> _FailingLink:
        self.links[uri] = _FailingLink(uri)
        return self.links[uri]

    def close(self) -> None:
        pass


def test_link_refusals_and_errors_reach_radio_stats_with_link_error_events_now_and_then():
    mission = load_mission(DEMO)
    driver = _FailingDriver()
    wall = [0.0]
    manager = RadioManager(mission, RadioManagerConfig(lockstep=False, require_takeoff=False, stats_period_s=1.0),
                           driver=driver, wall=lambda: wall[0])
    link = driver.links[manager.drones["cf2"].uri]

    def window(frame: int, setpoint_ok: bool) -> tuple[list[RadioStats], list[Event]]:
        wall[0] = float(frame)  # the mocap clock keeps wall time (a leap ahead of it is not taken)
        manager.on_frame(MocapFrame(frame, float(frame), ()))
        link.take = setpoint_ok
        manager.on_setpoint("cf2", _setpoint("cf2", frame, [0.0, 0.0, 1.0], frame_stamp=frame - 0.01))
        out = manager.poll()
        return _of(out, keys.RADIO_STATS, RadioStats), _of(out, keys.EVENTS, Event)

    assert window(0, True) == ([], [])  # the first poll opens the first window
    link.errors, link.last_error = 2, "Too many packets lost\nand more"
    (stats,), events = window(1, False)
    cf2 = next(s for s in stats.links if s.drone == "cf2")
    assert (cf2.sent, cf2.refused, cf2.setpoints, cf2.errors, cf2.last_error) == (2, 1, 1, 2, "Too many packets lost")
    assert [(e.kind, e.drone, e.data) for e in events] == [("link_error", "cf2", {"errors": 2, "new": 2})]
    assert "Too many packets lost" in events[0].message
    assert window(2, True)[1] == []  # no new error: no event
    link.errors += 1
    assert window(3, True)[1] == []  # a link that goes on failing: one event every LINK_ERROR_EVERY_S
    assert [e.data for e in window(int(1 + LINK_ERROR_EVERY_S), True)[1]] == [{"errors": 3, "new": 1}]
    manager.close()


def test_lockstep_traffic_tagged_far_past_the_open_tick_is_dropped_and_counted():
    """A setpoint for tick 1e10 left the flushing order there, and every later tick went out as late traffic."""
    loop = Loop(require_takeoff=False)
    loop.open_tick()
    assert not loop.manager.on_setpoint("cf1", _setpoint("cf1", 10**10, [1.2, 0, 0.5]))
    assert not loop.manager.on_command(RadioCommand(action="land", drones=("cf1",), stamp_s=0.0, tick=10**9))
    assert not loop.manager.on_sequencer_ack(TickAck(tick=500, source="sequencer", drones=()))
    assert loop.manager.bad == 3 and loop.manager._flushed_through == 0  # tick 0, nothing of the far ones
    out = loop.manager.on_setpoint("cf1", _setpoint("cf1", 1, [1.2, 0, 0.5]))  # a tick ahead of the open one: waits
    assert not _air(out) and 1 in loop.manager._pending


def test_an_input_whose_consequences_no_payload_can_carry_is_dropped_and_the_radio_goes_on(caplog):
    """A realtime clock tick at the codec's bound: every radio/stats stamp after it would be out of range."""
    from groundstation.processes.radio import InputGuard

    wall = [0.0]
    manager = RadioManager(load_mission(DEMO), RadioManagerConfig(lockstep=False, stats_period_s=0.5),
                           wall=lambda: wall[0])
    guard = InputGuard(manager, logging.getLogger("test.radio"))
    guard.run("tick", lambda: manager.on_tick(ClockTick(tick=1, t_s=1e12, dt_s=DT)))
    manager.on_frame(MocapFrame(1, 1e12, ()))
    assert not guard.run("poll", manager.poll)  # opens the stats window at 1e12
    wall[0] += 1.0  # the window is due: its stamp, 1e12 + 1 s, is out of range (and stays so: every poll is refused)
    assert not guard.run("poll", manager.poll) and not guard.run("poll", manager.poll)
    assert manager.bad == 2 and guard.refused == {"poll"}
    assert sum("led to a payload out of range" in r.message for r in caplog.records) == 1
    manager.close()
