"""Byte compatibility with cflib: the packets cflib's own Commander, HighLevelCommander, Localization and
Supervisor put on a link equal our encoder's, and our decoder reads them back in firmware units."""

from __future__ import annotations

import math
import random
import struct

import pytest

pytest.importorskip("cflib")

from cflib.crazyflie.commander import Commander  # noqa: E402
from cflib.crazyflie.high_level_commander import HighLevelCommander  # noqa: E402
from cflib.crazyflie.localization import Localization  # noqa: E402
from cflib.crazyflie.supervisor import Supervisor  # noqa: E402
from cflib.utils.encoding import compress_quaternion as cflib_compress  # noqa: E402
from cflib.utils.encoding import decompress_quaternion as cflib_decompress  # noqa: E402

from drivers.crtp import (  # noqa: E402
    EmergencyStop,
    ExternalPose,
    ExternalPosePacked,
    ExternalPosition,
    FullStateSetpoint,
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
    compress_quaternion,
    decode,
    decompress_quaternion,
)


class _Platform:
    def __init__(self, protocol_version: int) -> None:
        self._version = protocol_version

    def get_protocol_version(self) -> int:
        return self._version


class RecordingCrazyflie:
    """Stands in for cflib.crazyflie.Crazyflie: records the raw bytes of every packet cflib's classes send."""

    def __init__(self, protocol_version: int = 12) -> None:
        self.platform = _Platform(protocol_version)
        self.sent: list[bytes] = []
        self.supervisor = Supervisor(self)

    def add_port_callback(self, port, callback) -> None:
        pass

    def send_packet(self, pk) -> None:
        self.sent.append(bytes([pk.header]) + bytes(pk.data))

    def last(self) -> bytes:
        assert len(self.sent) == 1, self.sent
        return self.sent.pop()


def _f32(x: float) -> float:
    return struct.unpack("<f", struct.pack("<f", x))[0]


def _unit_quaternion(rng: random.Random) -> tuple[float, float, float, float]:
    q = [rng.gauss(0, 1) for _ in range(4)]
    n = math.sqrt(sum(v * v for v in q))
    return tuple(v / n for v in q)  # type: ignore[return-value]


def test_stop_setpoint_matches_cflib():
    cf = RecordingCrazyflie()
    Commander(cf).send_stop_setpoint()
    wire = cf.last()
    assert wire == StopSetpoint().encode().to_bytes() == b"\x7c\x00"
    assert decode(wire) == StopSetpoint()


def test_full_state_setpoint_matches_cflib_for_random_states():
    rng = random.Random(7)
    for _ in range(200):
        pos = tuple(rng.uniform(-5, 5) for _ in range(3))
        vel = tuple(rng.uniform(-2, 2) for _ in range(3))
        acc = tuple(rng.uniform(-9, 9) for _ in range(3))
        quat = _unit_quaternion(rng)
        rates = tuple(rng.uniform(-3, 3) for _ in range(3))  # rad/s: the firmware reads milliradians/s
        cf = RecordingCrazyflie()
        Commander(cf).send_full_state_setpoint(pos, vel, acc, quat, *rates)
        wire = cf.last()
        ours = FullStateSetpoint(pos, vel, acc, quat, *rates).encode().to_bytes()
        assert ours == wire
        assert wire[0] == 0x7C and len(wire) == 1 + 29
        back = decode(wire)
        assert isinstance(back, FullStateSetpoint)
        for got, want in zip(back.position + back.velocity + back.acceleration, pos + vel + acc):
            assert abs(got - want) < 1e-3 + 1e-12  # int16 millimetres, truncated
        for got, want in zip((back.roll_rate_rad_s, back.pitch_rate_rad_s, back.yaw_rate_rad_s), rates):
            assert abs(got - want) < 1e-3 + 1e-12
        comp = struct.unpack_from("<I", wire, 1 + 19)[0]
        assert back.orientation == pytest.approx(tuple(cflib_decompress(comp)), abs=1e-15)
        # q and -q are the same rotation; the compressed form keeps the largest component positive
        sign = 1.0 if sum(a * b for a, b in zip(back.orientation, quat)) >= 0 else -1.0
        assert [sign * v for v in back.orientation] == pytest.approx(quat, abs=4e-3)


def test_quaternion_compression_is_bit_identical_to_cflib():
    rng = random.Random(3)
    for _ in range(2000):
        q = _unit_quaternion(rng)
        comp = compress_quaternion(q)
        assert comp == cflib_compress(q)
        assert decompress_quaternion(comp) == pytest.approx(tuple(cflib_decompress(comp)), abs=1e-15)


def test_position_setpoint_matches_cflib():
    cf = RecordingCrazyflie()
    Commander(cf).send_position_setpoint(1.25, -0.5, 0.75, 90.0)
    wire = cf.last()
    assert wire == PositionSetpoint(1.25, -0.5, 0.75, 90.0).encode().to_bytes()
    assert wire[:2] == b"\x7c\x07"
    assert decode(wire) == PositionSetpoint(1.25, -0.5, 0.75, 90.0)


def test_velocity_world_setpoint_matches_cflib():
    cf = RecordingCrazyflie(protocol_version=12)
    Commander(cf).send_velocity_world_setpoint(0.3, -0.1, 0.2, 15.0)
    wire = cf.last()
    assert wire == VelocityWorldSetpoint(0.3, -0.1, 0.2, 15.0).encode().to_bytes()
    assert decode(wire) == VelocityWorldSetpoint(_f32(0.3), _f32(-0.1), _f32(0.2), 15.0)


def test_notify_setpoints_stop_matches_cflib():
    cf = RecordingCrazyflie()
    Commander(cf).send_notify_setpoint_stop(250)
    wire = cf.last()
    assert wire == NotifySetpointsStop(250).encode().to_bytes()
    assert wire[0] == 0x7D  # port 7 channel 1
    assert decode(wire) == NotifySetpointsStop(250)


def test_takeoff_and_land_match_cflib():
    cf = RecordingCrazyflie()
    hl = HighLevelCommander(cf)
    hl.takeoff(1.0, 2.5, group_mask=3, yaw=0.5)
    wire = cf.last()
    assert wire == Takeoff(1.0, 2.5, 0.5, False, 3).encode().to_bytes()
    assert wire[:2] == b"\x8c\x07"
    assert decode(wire) == Takeoff(1.0, 2.5, 0.5, False, 3)
    hl.takeoff(0.5, 1.0, yaw=None)  # cflib: yaw None means "keep the current yaw"
    assert decode(cf.last()) == Takeoff(0.5, 1.0, 0.0, True, 0)
    hl.land(0.0, 3.0, group_mask=1, yaw=-1.0)
    wire = cf.last()
    assert wire == Land(0.0, 3.0, -1.0, False, 1).encode().to_bytes()
    assert decode(wire) == Land(0.0, 3.0, -1.0, False, 1)


def test_go_to_matches_cflib_and_legacy_go_to_decodes():
    cf = RecordingCrazyflie(protocol_version=12)
    hl = HighLevelCommander(cf)
    hl.go_to(1.0, 2.0, 0.5, 0.25, 3.0, relative=True, linear=True, group_mask=2)
    wire = cf.last()
    assert wire == GoTo(1.0, 2.0, 0.5, 0.25, 3.0, True, True, 2).encode().to_bytes()
    assert decode(wire) == GoTo(1.0, 2.0, 0.5, 0.25, 3.0, True, True, 2)
    old = RecordingCrazyflie(protocol_version=7)  # firmware before protocol 8 gets GO_TO (code 4)
    HighLevelCommander(old).go_to(1.0, 2.0, 0.5, 0.25, 3.0, relative=False)
    legacy = old.last()
    assert legacy[1] == 4
    assert decode(legacy) == GoTo(1.0, 2.0, 0.5, 0.25, 3.0, False, False, 0)


def test_high_level_stop_and_group_mask_match_cflib():
    cf = RecordingCrazyflie()
    hl = HighLevelCommander(cf)
    hl.stop(group_mask=4)
    wire = cf.last()
    assert wire == HighLevelStop(4).encode().to_bytes() == b"\x8c\x03\x04"
    assert decode(wire) == HighLevelStop(4)
    hl.set_group_mask(6)
    wire = cf.last()
    assert wire == SetGroupMask(6).encode().to_bytes() == b"\x8c\x00\x06"
    assert decode(wire) == SetGroupMask(6)


def test_external_position_and_pose_match_cflib():
    cf = RecordingCrazyflie()
    loc = Localization(cf)
    loc.send_extpos([1.5, -2.0, 0.25])
    wire = cf.last()
    assert wire == ExternalPosition(1.5, -2.0, 0.25).encode().to_bytes()
    assert wire[0] == 0x6C
    assert decode(wire) == ExternalPosition(1.5, -2.0, 0.25)
    loc.send_extpose([1.5, -2.0, 0.25], [0.0, 0.0, 0.5, 0.75])
    wire = cf.last()
    assert wire == ExternalPose(1.5, -2.0, 0.25, 0.0, 0.0, 0.5, 0.75).encode().to_bytes()
    assert wire[:2] == b"\x6d\x08"
    assert decode(wire) == ExternalPose(1.5, -2.0, 0.25, 0.0, 0.0, 0.5, 0.75)


def test_packed_external_pose_follows_the_firmware_layout():
    # cflib has no packed-pose sender: build the firmware's extPosePackedItem with struct and cflib's compression
    q1, q2 = (0.0, 0.0, 0.38268343, 0.92387953), (0.1, -0.2, 0.3, 0.927)
    reference = (
        bytes([0x6D, 9])
        + struct.pack("<BhhhI", 0x01, 1234, -567, 890, cflib_compress(q1))
        + struct.pack("<BhhhI", 0x2A, -1, 0, 32767, cflib_compress(q2))
    )
    ours = ExternalPosePacked(
        (PackedPose(0x01, (1.2345, -0.5679, 0.89), q1), PackedPose(0x2A, (-0.0019, 0.0, 32.767), q2))
    ).encode().to_bytes()
    assert ours == reference
    back = decode(reference)
    assert isinstance(back, ExternalPosePacked)
    assert [p.drone_id for p in back.poses] == [0x01, 0x2A]
    assert back.poses[0].position == (1.234, -0.567, 0.89)
    assert back.poses[1].quaternion == pytest.approx(tuple(cflib_decompress(cflib_compress(q2))), abs=1e-15)


def test_emergency_stop_supervisor_and_legacy_localization_match_cflib():
    cf = RecordingCrazyflie(protocol_version=12)
    cf.supervisor.send_emergency_stop()
    wire = cf.last()
    assert wire == EmergencyStop("supervisor").encode().to_bytes() == b"\x9d\x03"
    assert decode(wire) == EmergencyStop("supervisor")
    old = RecordingCrazyflie(protocol_version=11)
    with pytest.warns(UserWarning):
        old.supervisor.send_emergency_stop()
    wire = old.last()
    assert wire == EmergencyStop("localization").encode().to_bytes() == b"\x6d\x03"
    assert decode(wire) == EmergencyStop("localization")
