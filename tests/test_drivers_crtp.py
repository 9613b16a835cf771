"""The CRTP codec on its own: header bytes, malformed packets as errors with reasons, encoder range checks."""

from __future__ import annotations

import random

import pytest

from drivers.crtp import (
    CrtpPacket,
    DecodeError,
    EmergencyStop,
    ExternalPosePacked,
    FullStateSetpoint,
    GoTo,
    NullPacket,
    PackedPose,
    PositionSetpoint,
    Takeoff,
    decode,
    header_byte,
    pack_poses,
)


def test_header_byte_sets_the_legacy_bits():
    assert header_byte(7, 0) == 0x7C
    assert header_byte(8, 0) == 0x8C
    assert header_byte(6, 1) == 0x6D
    assert header_byte(15, 3) == 0xFF
    assert CrtpPacket(9, 1, b"\x03").to_bytes() == b"\x9d\x03"


def test_decoder_ignores_bits_2_and_3_like_the_firmware():
    # cflib's radio driver reuses bits 2-3 as safelink counters on the air
    wire = bytearray(PositionSetpoint(1.0, 2.0, 3.0, 0.0).encode().to_bytes())
    for bits in (0b0000, 0b0100, 0b1000):
        wire[0] = 0x70 | bits
        assert decode(bytes(wire)) == PositionSetpoint(1.0, 2.0, 3.0, 0.0)


def test_null_packet_is_the_0xff_byte():
    assert NullPacket().encode().to_bytes() == b"\xff"
    assert decode(b"\xff") == NullPacket()


@pytest.mark.parametrize(
    ("raw", "kind", "words"),
    [
        (b"", "empty", "empty"),
        (b"\x7c" + bytes(31), "length", "exceeds"),
        (b"\x7c\x07\x00\x00", "length", "position setpoint: expected 17"),
        (b"\x7c\x06" + bytes(10), "length", "full-state setpoint: expected 29"),
        (b"\x7c\x63", "type", "setpoint type 99"),
        (b"\x7c", "length", "without a type byte"),
        (b"\x7d\x05", "type", "meta command 5"),
        (b"\x7e\x00", "channel", "channels 0 and 1"),
        (b"\x8c\x07\x00", "length", "takeoff: expected 15"),
        (b"\x8c\x2a", "type", "high-level command 42"),
        (b"\x8d\x07", "channel", "channel 0"),
        (b"\x6c\x00\x00", "length", "external position: expected 12"),
        (b"\x6d\x09" + bytes(12), "length", "packed external pose"),
        (b"\x6d\x09", "length", "packed external pose"),
        (b"\x6d\x63", "type", "localization type 99"),
        (b"\x6e" + bytes(7), "channel", "localization channel 2"),
        (b"\x9d\x01\x01", "type", "supervisor command 1"),
        (b"\x9d\x03\x00", "length", "emergency stop: expected 1"),
        (b"\x9c\x03", "channel", "channel 1"),
        (b"\x1c\x00", "port", "port 1 (no such port)"),
        (b"\x2c\x00", "port", "port 2 (PARAM)"),
        (b"\xfc\x00", "channel", "link-control"),
    ],
)
def test_malformed_packets_are_errors_with_reasons(raw, kind, words):
    result = decode(raw)
    assert isinstance(result, DecodeError)
    assert result.kind == kind
    assert words in result.reason
    assert result.raw == raw


def test_random_bytes_never_raise():
    rng = random.Random(11)
    decoded = 0
    for _ in range(5000):
        raw = bytes(rng.randrange(256) for _ in range(rng.randrange(0, 33)))
        result = decode(raw)
        decoded += not isinstance(result, DecodeError)
    assert decoded > 0  # some random frames are valid packets (e.g. any 17 bytes after 0x7C 0x07)


def test_encoders_refuse_values_the_firmware_cannot_hold():
    with pytest.raises(ValueError, match=r"position.x = 40.0"):
        FullStateSetpoint((40.0, 0, 0), (0, 0, 0), (0, 0, 0), (0, 0, 0, 1), 0, 0, 0).encode()
    with pytest.raises(ValueError, match="finite non-zero quaternion"):
        FullStateSetpoint((0, 0, 0), (0, 0, 0), (0, 0, 0), (0, 0, 0, 0), 0, 0, 0).encode()
    with pytest.raises(ValueError, match="1 to 2 poses"):
        ExternalPosePacked(()).encode()
    with pytest.raises(ValueError, match="via"):
        EmergencyStop("radio")


def test_pack_poses_splits_into_packets_of_two():
    poses = [PackedPose(i, (0.1 * i, 0.0, 1.0), (0.0, 0.0, 0.0, 1.0)) for i in range(5)]
    packets = pack_poses(poses)
    assert [len(p.poses) for p in packets] == [2, 2, 1]
    assert all(len(p.encode().payload) <= 30 for p in packets)
    assert [pose.drone_id for p in packets for pose in decode(p.encode()).poses] == [0, 1, 2, 3, 4]


def test_decoded_values_are_typed_dataclasses():
    msg = decode(GoTo(1, 2, 3, 0.5, 2.0, relative=True).encode())
    assert isinstance(msg, GoTo) and msg.relative is True and msg.linear is False
    takeoff = decode(Takeoff(1.0, 2.0, use_current_yaw=True).encode())
    assert isinstance(takeoff, Takeoff) and takeoff.use_current_yaw is True
