"""The motion-capture emitter in lockstep, its payload codec, and frames over a real zenoh session on loopback."""

from __future__ import annotations

import json
import math
import queue

import numpy as np
import pytest

from drivers.mocap_frame import MocapFrame, RigidBody
from groundstation.bus.codec import PayloadError
from groundstation.bus.session import close_quietly, free_tcp_port, open_session
from groundstation.errors import InputError
from sim_backend.crazyflie import VirtualCrazyflie
from sim_backend.mocap import MocapConfig, MocapEmitter
from sim_backend.mocap_publisher import MOCAP_KEY, MocapPublisher
from sim_backend.obstacles import SinusoidalObstacle
from sim_backend.world import World, WorldConfig


def _world(physics_hz: float = 240.0) -> World:
    world = World(WorldConfig(physics_hz=physics_hz))
    world.add_crazyflie(VirtualCrazyflie("cf1", (0.5, -1.0, 0.0), uri="radio://0/80/2M/E7E7E7E701", yaw=0.3))
    world.add_crazyflie(VirtualCrazyflie("cf2", (1.5, 2.0, 0.0), uri="radio://0/80/2M/E7E7E7E702"))
    world.add_obstacle(SinusoidalObstacle("walker", (0.0, 3.0), 0.3, (1.0, 0.0), amplitude=1.0, omega=0.9))
    return world


def _collect(world: World, emitter: MocapEmitter, seconds: float) -> list[MocapFrame]:
    frames: list[MocapFrame] = []
    world.run_for(seconds, on_step=lambda w: frames.extend(emitter.poll(w)))
    return frames


@pytest.mark.parametrize("physics_hz", [240.0, 500.0])
def test_frames_come_at_120_hz_of_sim_time_with_a_continuous_counter(physics_hz):
    world = _world(physics_hz)
    emitter = MocapEmitter(MocapConfig(seed=1))
    frames = emitter.poll(world) + _collect(world, emitter, 5.0)
    numbers = [f.frame for f in frames]
    assert numbers == list(range(len(frames)))
    rate = (len(frames) - 1) / (frames[-1].timestamp - frames[0].timestamp)
    assert rate == pytest.approx(120.0, rel=0.05)
    assert len(frames) == 601  # t = 0, 1/120, ..., 5
    assert all(f.timestamp == pytest.approx(k / 120.0, abs=1e-12) for k, f in enumerate(frames))
    assert [b.name for b in frames[0].bodies] == ["cf1", "cf2", "walker"]


def test_poses_are_interpolated_to_the_capture_instant():
    world = _world(physics_hz=500.0)  # captures fall between steps
    emitter = MocapEmitter(MocapConfig(position_noise_std=0.0))
    frames = _collect(world, emitter, 2.0)
    walker = world.obstacles["walker"]
    for f in frames[1:]:
        x, y = walker.position(f.timestamp)
        assert f.body("walker").position[:2] == pytest.approx((x, y), abs=2e-5)


def test_noise_has_the_configured_standard_deviation():
    world = _world()
    emitter = MocapEmitter(MocapConfig(position_noise_std=0.01, rotation_noise_std=0.02, seed=3))
    frames = _collect(world, emitter, 5.0)
    errors = np.array([np.subtract(f.body("cf2").position, (1.5, 2.0, 0.0)) for f in frames])
    assert errors.std(axis=0) == pytest.approx([0.01] * 3, rel=0.10)
    assert np.abs(errors.mean(axis=0)).max() < 0.002
    # rotation noise: angle between the reported and the true orientation (identity for cf2)
    angles = np.array([2 * math.acos(min(1.0, abs(f.body("cf2").quaternion[3]))) for f in frames])
    # the angle of a 3-D Gaussian rotation vector is Maxwell distributed: rms = sqrt(3) * sigma
    assert math.sqrt(np.mean(angles**2)) == pytest.approx(math.sqrt(3) * 0.02, rel=0.10)
    yaw_quat = frames[0].body("cf1").quaternion
    assert np.linalg.norm(yaw_quat) == pytest.approx(1.0)


def test_dropouts_and_latency():
    world = _world()
    emitter = MocapEmitter(MocapConfig(latency_s=0.025, dropout_probability=0.1, seed=5))
    released_at: list[tuple[float, MocapFrame]] = []
    world.run_for(5.0, on_step=lambda w: released_at.extend((w.time, f) for f in emitter.poll(w)))
    delays = [t - f.timestamp for t, f in released_at]
    assert min(delays) >= 0.025 - 1e-9 and max(delays) < 0.025 + world.dt + 1e-9
    bodies = [b for _, f in released_at for b in f.bodies]
    occluded = sum(b.occluded for b in bodies)
    assert occluded / len(bodies) == pytest.approx(0.1, abs=0.02) and occluded == emitter.dropouts
    assert all(b.position is None and b.quaternion is None for b in bodies if b.occluded)


def test_same_seed_same_frames():
    a = _collect(_world(), MocapEmitter(MocapConfig(position_noise_std=0.01, seed=9)), 1.0)
    b = _collect(_world(), MocapEmitter(MocapConfig(position_noise_std=0.01, seed=9)), 1.0)
    assert a == b


def test_config_is_checked():
    with pytest.raises(InputError, match="mocap.rate_hz"):
        MocapConfig(rate_hz=0)
    with pytest.raises(InputError, match="mocap.dropout_probability"):
        MocapConfig(dropout_probability=1.5)


def test_payload_round_trips():
    frame = MocapFrame(
        42,
        0.35,
        (RigidBody("cf1", (1.0, -2.0, 0.5), (0.0, 0.0, 0.6, 0.8)), RigidBody("cf2", None, None)),
    )
    payload = frame.encode()
    doc = json.loads(payload)
    assert doc["v"] == 1 and doc["bodies"][1] == {"name": "cf2", "p": None, "q": None, "occluded": True}
    assert MocapFrame.decode(payload) == frame


@pytest.mark.parametrize(("position", "timestamp"), [((1.0, math.nan, 0.5), 0.35), ((1.0, 2.0, 0.5), math.inf)])
def test_a_frame_with_a_non_finite_number_is_refused_when_encoded(position, timestamp):
    frame = MocapFrame(42, timestamp, (RigidBody("cf1", position, (0.0, 0.0, 0.0, 1.0)),))
    with pytest.raises(ValueError, match="mocap frame 42: .*non-finite"):
        frame.encode()


@pytest.mark.parametrize(
    ("payload", "field", "words"),
    [
        (b"\xff\xfe", "", "not JSON"),
        (b"[1, 2]", "", "JSON object"),
        (b'{"v": 2, "frame": 0, "t": 0, "bodies": []}', "v", "unsupported payload version 2"),
        (b'{"frame": 0, "t": 0, "bodies": []}', "v", "version None"),
        (b'{"v": 1, "frame": -1, "t": 0, "bodies": []}', "frame", "non-negative integer"),
        (b'{"v": 1, "frame": 0, "t": "x", "bodies": []}', "t", "finite number"),
        (b'{"v": 1, "frame": 0, "t": 0, "bodies": {}}', "bodies", "list"),
        (b'{"v": 1, "frame": 0, "t": 0, "bodies": [{"name": "", "occluded": true}]}', "bodies[0].name", "non-empty"),
        (b'{"v": 1, "frame": 0, "t": 0, "bodies": [{"name": "a", "p": [0, 0], "q": [0, 0, 0, 1], "occluded": false}]}', "bodies[0].p", "[x, y, z]"),
        (b'{"v": 1, "frame": 0, "t": 0, "bodies": [{"name": "a", "p": [0, 0, 0], "q": [0, 0, 0, 2], "occluded": false}]}', "bodies[0].q", "unit quaternion"),
        (b'{"v": 1, "frame": 0, "t": 0, "bodies": [{"name": "a", "p": [0, 0, 0], "q": [0, 0, 0, 1]}]}', "bodies[0].occluded", "true or false"),
        # beyond what a payload may carry: the tracker's states, the radio's float32 poses and stats raised
        (b'{"v": 1, "frame": 0, "t": 0, "bodies": [{"name": "a", "p": [1e13, 0, 1], "q": [0, 0, 0, 1], '
         b'"occluded": false}]}', "bodies[0].p", "within +-1e+12 m"),
        (b'{"v": 1, "frame": 0, "t": 2e12, "bodies": []}', "t", "finite number of seconds 0-1e+12"),
        (b'{"v": 1, "frame": 0, "t": -1, "bodies": []}', "t", "finite number of seconds 0-1e+12"),
        (b'{"v": true, "frame": 0, "t": 0, "bodies": []}', "v", "unsupported payload version True"),
        (b'{"v": 1, "frame": 1099511627776, "t": 0, "bodies": []}', "frame", "up to 1e+12"),  # the states' frame_id
        (b'{"v": 1, "frame": 0, "t": 0, "bodies": [{"name": "a", "occluded": true}, {"name": "a", "occluded": true}]}',
         "bodies[1].name", "'a' is also bodies[0]"),
    ],
)
def test_malformed_payloads_are_rejected_with_the_field(payload, field, words):
    with pytest.raises(PayloadError) as err:
        MocapFrame.decode(payload)
    assert err.value.reason.startswith(f"mocap frame {field}:" if field else "mocap frame:")
    assert words in err.value.reason


def test_frames_arrive_over_a_real_zenoh_session_on_loopback():
    port = free_tcp_port()
    sim_side = open_session(listen=[f"tcp/127.0.0.1:{port}"])
    tracker_side = open_session(connect=[f"tcp/127.0.0.1:{port}"])
    try:
        received: queue.Queue[bytes] = queue.Queue()
        publisher = MocapPublisher(sim_side, block=True)
        assert not publisher.has_subscribers  # nobody listens yet
        tracker_side.declare_subscriber(MOCAP_KEY, lambda sample: received.put(sample.payload.to_bytes()))
        assert publisher.wait_for_subscribers(10.0), "the subscriber never became visible to the publisher"
        world = _world()
        emitter = MocapEmitter(MocapConfig(seed=2))
        sent = _collect(world, emitter, 0.5)
        for frame in sent:
            publisher.publish(frame)
        got = [MocapFrame.decode(received.get(timeout=5.0)) for _ in sent]
        assert [f.frame for f in got] == [f.frame for f in sent]
        assert got[-1].body("cf1").position == pytest.approx(sent[-1].body("cf1").position, abs=1e-6)
        publisher.close()
    finally:
        close_quietly(tracker_side)
        close_quietly(sim_side)
