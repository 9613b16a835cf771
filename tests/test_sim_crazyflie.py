"""Firmware behaviours of the virtual Crazyflie, commanded through the mocked radio on the sim clock."""

from __future__ import annotations

import math
import random

import pytest

from drivers.crtp import (
    CrtpPacket,
    EmergencyStop,
    ExternalPose,
    ExternalPosePacked,
    GoTo,
    HighLevelStop,
    Land,
    NotifySetpointsStop,
    PackedPose,
    PositionSetpoint,
    SetGroupMask,
    StopSetpoint,
    Takeoff,
    VelocityWorldSetpoint,
)
from drivers.mock_radio import LinkConditions, MockRadioConfig, MockRadioDriver
from groundstation.errors import InputError
from sim_backend.crazyflie import CrazyflieConfig, VirtualCrazyflie
from sim_backend.world import World

G = 9.81


def _setup(uris=("radio://0/80/2M/E7E7E7E701",), radio=None, config=None):
    world = World(radio=radio or MockRadioConfig(seed=0))
    cfs = [
        world.add_crazyflie(VirtualCrazyflie(f"cf{i + 1}", (1.0 * i, 0.0, 0.0), uri=uri, config=config))
        for i, uri in enumerate(uris)
    ]
    driver = MockRadioDriver(world.radio)
    links = [driver.connect(uri) for uri in uris]
    return world, cfs, links


def _stream(world: World, link, message, seconds: float, period: float = 0.02) -> None:
    """Send `message` every `period` of sim time for `seconds`."""
    for _ in range(round(seconds / period)):
        link.send(message.encode())
        world.run_for(period)


def _dist(a, b) -> float:
    return math.dist(a, b)


def test_idle_on_the_floor_until_takeoff_then_reaches_the_height_smoothly():
    world, (cf,), (link,) = _setup()
    world.run_for(1.0)
    assert cf.status == "idle" and not cf.motors_on and cf.position == [0.0, 0.0, 0.0]
    assert cf.battery_voltage == 4.2  # no drain with the motors off
    link.send(Takeoff(1.0, 2.0).encode())
    heights, speeds = [], []
    world.run_for(2.0, on_step=lambda w: (heights.append(cf.position[2]), speeds.append(cf.velocity[2])))
    assert heights[len(heights) // 2] == pytest.approx(0.5, abs=0.05)  # the 7th-order polynomial is symmetric
    rising = heights[: int(0.85 * len(heights))]
    assert all(b >= a - 1e-9 for a, b in zip(rising, rising[1:]))
    assert max(heights) < 1.02  # the acceleration's first-order lag overshoots by about a centimetre
    assert max(speeds) < 1.25  # peak of the polynomial: 35/16 * 1 m / 2 s = 1.09 m/s
    world.run_for(1.0)
    assert cf.position[2] == pytest.approx(1.0, abs=0.02)
    assert cf.status == "hovering" and cf.motors_on
    assert cf.battery_voltage < 4.2


def test_high_level_hover_needs_no_stream_and_lands_to_motors_off():
    world, (cf,), (link,) = _setup()
    link.send(Takeoff(1.0, 1.5).encode())
    world.run_for(7.0)  # far past the watchdog timeouts: they only watch low-level setpoints
    assert cf.status == "hovering" and cf.position[2] == pytest.approx(1.0, abs=0.01)
    link.send(Takeoff(2.0, 1.0).encode())
    world.run_for(0.1)
    assert cf.ignored["takeoff while not landed"] == 1
    link.send(Land(0.0, 2.0).encode())
    world.run_for(0.5)
    assert cf.status == "landing"
    world.run_for(2.0)
    assert cf.status == "idle" and not cf.motors_on and cf.position[2] == 0.0


def test_go_to_absolute_relative_and_linear():
    world, (cf,), (link,) = _setup()
    link.send(Takeoff(1.0, 1.5).encode())
    world.run_for(2.0)
    link.send(GoTo(1.0, -1.0, 1.5, math.pi / 2, 2.0).encode())
    world.run_for(2.5)
    assert _dist(cf.position, (1.0, -1.0, 1.5)) < 0.02
    assert cf.yaw == pytest.approx(math.pi / 2, abs=0.01)
    link.send(GoTo(0.5, 0.0, -0.5, 0.0, 1.5, relative=True).encode())
    world.run_for(2.0)
    assert _dist(cf.position, (1.5, -1.0, 1.0)) < 0.02
    link.send(GoTo(-1.5, -1.0, 1.0, 0.0, 6.0, linear=True).encode())
    xs = []
    world.run_for(6.0, on_step=lambda w: xs.append(cf.position[0]))
    speeds = [(b - a) * world.config.physics_hz for a, b in zip(xs, xs[1:])]
    middle = speeds[4 * len(speeds) // 10 : 8 * len(speeds) // 10]  # constant speed once the start transient settled
    assert min(middle) == pytest.approx(-0.5, abs=0.03) and max(middle) == pytest.approx(-0.5, abs=0.03)


def test_low_level_setpoints_are_tracked_and_take_priority_over_high_level():
    world, (cf,), (link,) = _setup()
    _stream(world, link, PositionSetpoint(0.5, 0.5, 1.0, 45.0), 3.0)  # from the floor: the motors start
    assert cf.status == "streaming" and _dist(cf.position, (0.5, 0.5, 1.0)) < 0.02
    assert cf.yaw == pytest.approx(math.radians(45), abs=0.01)
    link.send(GoTo(3.0, 3.0, 1.0, 0.0, 1.0).encode())
    _stream(world, link, PositionSetpoint(0.5, 0.5, 1.0, 45.0), 1.0)
    assert cf.ignored["low-level setpoints have priority until notify-setpoints-stop"] == 1
    assert _dist(cf.position, (0.5, 0.5, 1.0)) < 0.02
    link.send(NotifySetpointsStop(0).encode())
    world.run_for(3.0)  # the high-level commander holds: no watchdog landing
    assert cf.status == "hovering" and _dist(cf.position, (0.5, 0.5, 1.0)) < 0.03
    link.send(GoTo(1.0, 0.5, 1.0, 0.0, 1.0).encode())
    world.run_for(1.5)
    assert _dist(cf.position, (1.0, 0.5, 1.0)) < 0.02


def test_each_streamed_setpoint_replaces_the_last_whatever_its_kind():
    world, (cf,), (link,) = _setup()
    _stream(world, link, PositionSetpoint(0.5, 0.5, 1.0, 0.0), 3.0)
    assert _dist(cf.position, (0.5, 0.5, 1.0)) < 0.02
    _stream(world, link, VelocityWorldSetpoint(0.5, 0.0, 0.0, 0.0), 2.0)  # no position term: it flies on in x
    assert cf.velocity[0] == pytest.approx(0.5, abs=0.02) and cf.position[0] > 1.3
    _stream(world, link, PositionSetpoint(-0.5, 0.0, 1.2, 90.0), 3.0)
    assert _dist(cf.position, (-0.5, 0.0, 1.2)) < 0.02 and cf.yaw == pytest.approx(math.pi / 2, abs=0.01)


def test_notify_setpoints_stop_hands_over_after_the_remain_valid_time_or_at_the_next_command():
    world, (cf,), (link,) = _setup()
    _stream(world, link, PositionSetpoint(0.0, 0.0, 1.0), 3.0)
    link.send(NotifySetpointsStop(300).encode())
    world.run_for(0.25)
    assert cf.status == "streaming"  # the last setpoint stays valid for 300 ms
    world.run_for(0.1)
    assert cf.status == "hovering"
    _stream(world, link, PositionSetpoint(0.0, 0.0, 1.2), 1.0)
    link.send(NotifySetpointsStop(1000).encode())
    link.send(Land(0.0, 2.0).encode())  # a high-level command right after takes over at once
    world.run_for(0.1)
    assert cf.status == "landing"


def test_watchdog_holds_after_half_a_second_and_lands_after_two():
    world, (cf,), (link,) = _setup()
    link.send(Takeoff(1.0, 1.5).encode())
    world.run_for(2.0)
    _stream(world, link, VelocityWorldSetpoint(0.5, 0.0, 0.0, 0.0), 2.0)
    assert cf.velocity[0] == pytest.approx(0.5, abs=0.02)
    last = world.time - 0.02  # when the last setpoint went out
    world.run_for(last + 0.45 - world.time)
    assert cf.status == "streaming" and cf.velocity[0] == pytest.approx(0.5, abs=0.02)  # still valid
    held = []
    world.run_for(0.1, on_step=lambda w: held.append(tuple(cf.position)) if cf.status == "hold" and not held else None)
    assert cf.status == "hold"
    held = held[0]
    world.run_for(last + 1.95 - world.time)
    assert cf.status == "hold"
    assert _dist(cf.position, held) < 0.05 and abs(cf.velocity[0]) < 0.05  # stopped where the hold began
    world.run_for(0.1)
    assert cf.status == "landing"
    world.run_for(3.5)
    assert cf.status == "idle" and not cf.motors_on and cf.position[2] == 0.0
    assert abs(cf.position[0] - held[0]) < 0.05  # landed below the hold point


def test_emergency_stop_cuts_the_motors_and_the_drone_falls():
    world, (cf,), (link,) = _setup()
    link.send(Takeoff(1.0, 1.5).encode())
    world.run_for(3.0)
    link.send(EmergencyStop().encode())
    world.run_for(0.2 + 0.002 + world.dt)  # 2 ms on the air, then the next step handles it
    assert not cf.motors_on and cf.status == "emergency"
    assert cf.position[2] == pytest.approx(1.0 - 0.5 * G * 0.2**2, abs=0.02)
    world.run_for(1.0)
    assert cf.position[2] == 0.0 and cf.velocity == [0.0, 0.0, 0.0]
    link.send(Takeoff(1.0, 1.0).encode())
    world.run_for(1.0)
    assert cf.position[2] == 0.0 and cf.ignored["locked by emergency stop"] == 1
    cf.reboot()
    link.send(Takeoff(1.0, 1.0).encode())
    world.run_for(1.5)
    assert cf.position[2] == pytest.approx(1.0, abs=0.03)


def test_legacy_emergency_stop_stop_setpoint_and_high_level_stop_also_drop_the_drone():
    world, cfs, links = _setup(["radio://0/80/2M/E7E7E7E701", "radio://0/80/2M/E7E7E7E702", "radio://0/80/2M/E7E7E7E703"])
    broadcast = MockRadioDriver(world.radio).connect("radio://0/80/2M/FFE7E7E7E7")
    broadcast.send(Takeoff(1.0, 1.5).encode())
    world.run_for(2.5)
    for link, message in zip(links, (EmergencyStop("localization"), StopSetpoint(), HighLevelStop())):
        link.send(message.encode())
    world.run_for(0.3)
    assert all(cf.mode.value == "falling" for cf in cfs)
    world.run_for(0.5)
    assert [cf.position[2] for cf in cfs] == [0.0, 0.0, 0.0]
    assert [cf.status for cf in cfs] == ["emergency", "idle", "idle"]


def test_broadcast_reaches_all_drones_on_a_channel_and_none_on_another():
    world, cfs, links = _setup(["radio://0/80/2M/E7E7E7E701", "radio://0/80/2M/E7E7E7E702", "radio://0/90/2M/E7E7E7E703"])
    MockRadioDriver(world.radio).connect("radio://0/80/2M/FFE7E7E7E7").send(Takeoff(1.0, 1.5).encode())
    world.run_for(2.5)
    assert [cf.position[2] for cf in cfs] == [pytest.approx(1.0, abs=0.02), pytest.approx(1.0, abs=0.02), 0.0]
    assert [cf.status for cf in cfs] == ["hovering", "hovering", "idle"]


def test_group_mask_selects_which_drones_obey_a_broadcast():
    world, cfs, links = _setup(["radio://0/80/2M/E7E7E7E701", "radio://0/80/2M/E7E7E7E702"])
    links[0].send(SetGroupMask(0b10).encode())
    world.run_for(0.1)
    MockRadioDriver(world.radio).connect("radio://0/80/2M/FFE7E7E7E7").send(Takeoff(1.0, 1.0, group_mask=0b10).encode())
    world.run_for(1.5)
    assert [cf.status for cf in cfs] == ["hovering", "idle"]
    assert cfs[1].ignored["not in the command's group"] == 1


def test_twenty_percent_loss_shows_in_link_stats_and_the_drone_still_follows():
    world, (cf,), (link,) = _setup(radio=MockRadioConfig(LinkConditions(loss=0.2, latency_s=0.002, jitter_s=0.001), seed=4))
    statuses = set()
    target = (1.0, -0.5, 0.8)
    for k in range(300):  # 6 s at 50 Hz
        link.send(PositionSetpoint(*target).encode())
        world.run_for(0.02, on_step=lambda w: statuses.add(cf.status) if k >= 10 else None)
    stats = link.stats()
    assert stats.sent == 300 and stats.delivered + stats.lost == 300
    assert stats.loss_rate == pytest.approx(0.2, abs=0.05)
    assert stats.latency_mean_s == pytest.approx(0.003, abs=0.0005)
    assert statuses == {"streaming"}  # gaps of a few packets never reach the 0.5 s watchdog
    assert _dist(cf.position, target) < 0.02


def test_malformed_packets_are_rejected_with_a_reason_and_counted():
    world, (cf,), (link,) = _setup()
    for packet in (
        CrtpPacket(7, 0, b"\x07\x00\x00"),  # position setpoint, wrong length
        CrtpPacket(7, 0, b"\x63"),  # no such setpoint type
        CrtpPacket(1, 0, b"\x00"),  # no such port
        CrtpPacket(8, 0, b"\x2a"),  # no such high-level command
        PositionSetpoint(float("nan"), 0.0, 1.0).encode(),
        Takeoff(1.0, 0.0).encode(),  # zero duration
    ):
        link.send(packet)
    cf.receive(b"")  # an empty datagram, as UDP could bring
    world.run_for(0.1)
    assert dict(cf.rejected) == {"length": 1, "type": 2, "port": 1, "value": 2, "empty": 1}
    reasons = [reason for _, reason in cf.rejections]
    assert any("position setpoint: expected 17 payload bytes, found 3" in r for r in reasons)
    assert any("non-finite" in r for r in reasons) and any("duration must be > 0 s" in r for r in reasons)
    assert cf.status == "idle" and cf.packets_received == 7 and cf.state().rejected == 7


def test_external_pose_is_kept_as_the_estimate_and_packed_poses_find_their_drone():
    world, (cf,), (link,) = _setup()
    link.send(ExternalPose(0.1, 0.2, 0.3, 0.0, 0.0, 0.0, 1.0).encode())
    world.run_for(0.05)
    assert cf.estimate.position == pytest.approx((0.1, 0.2, 0.3)) and cf.estimate.quaternion == (0.0, 0.0, 0.0, 1.0)
    packed = ExternalPosePacked(
        (PackedPose(7, (2.0, 2.0, 1.0), (0.0, 0.0, 0.0, 1.0)), PackedPose(1, (0.5, -0.5, 0.25), (0.0, 0.0, 0.0, 1.0)))
    )
    MockRadioDriver(world.radio).connect("radio://0/80/2M/FFE7E7E7E7").send(packed.encode())
    world.run_for(0.05)
    assert cf.estimate.position == (0.5, -0.5, 0.25)  # id 1 = last byte of E7E7E7E701
    assert cf.peers[7].position == (2.0, 2.0, 1.0)


def test_battery_drains_with_flight_time_through_the_crazyswarm2_thresholds():
    config = CrazyflieConfig(flight_endurance_s=10.0)
    world, (cf,), (link,) = _setup(config=config)
    link.send(Takeoff(1.0, 1.0).encode())
    world.run_for(5.0)
    assert cf.battery_voltage == pytest.approx(4.2 - 0.5 * 5.0 / 10.0, abs=0.01) and cf.battery_state == "ok"
    world.run_for(3.5)
    assert cf.battery_state == "warning"  # <= 3.8 V
    world.run_for(1.6)
    assert cf.battery_state == "critical"  # <= 3.7 V


def test_bad_configuration_and_positions_are_input_errors():
    with pytest.raises(InputError, match="crazyflie.max_acceleration"):
        CrazyflieConfig(max_acceleration=-1)
    with pytest.raises(InputError, match="crazyflie.watchdog_hold_s"):
        CrazyflieConfig(watchdog_hold_s=3.0)
    with pytest.raises(InputError, match="cf9.initial_position"):
        VirtualCrazyflie("cf9", (0.0, float("nan"), 0.0))
    with pytest.raises(InputError, match="cf9.uri"):
        VirtualCrazyflie("cf9", (0.0, 0.0, 0.0), uri="radio://0/300/2M/E7E7E7E701")


def test_random_frames_never_break_the_firmware():
    rng = random.Random(2)
    world, (cf,), _ = _setup()
    headers = [0x7C, 0x7D, 0x8C, 0x6C, 0x6D, 0x9D, 0xFF]
    for k in range(3000):
        size = rng.randrange(0, 31)
        head = bytes([rng.choice(headers)]) if k % 2 else b""
        cf.receive(head + bytes(rng.randrange(256) for _ in range(size)))
        if k % 50 == 0:
            world.step()
    world.run_for(1.0)
    assert cf.packets_received == 3000
    assert sum(cf.rejected.values()) > 1000  # and the rest was handled without an exception
