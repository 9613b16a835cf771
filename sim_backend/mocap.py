"""The motion-capture emitter: every rigid body's pose at a fixed rate of sim time, with noise, latency, dropouts.

Frames are captured at the instants k / rate_hz of sim time (frame numbers count
up by one per frame, from 0). When a capture instant falls between two physics
steps the true poses are interpolated linearly between them (quaternions by
normalised lerp), so the timestamps are exact whatever the physics rate. Each
captured pose gets Gaussian position noise (std per axis, m) and a random
small rotation (rotation-vector std per axis, rad); each body is occluded in a
frame with probability `dropout_probability` (it is listed with no pose). A
frame becomes available `latency_s` after its capture. Seeded: the same seed
gives the same frames.

Drive it in lockstep: after each world step, `emitter.poll(world)` returns
the frames released by now.
"""

from __future__ import annotations

import math
from collections import deque
from dataclasses import dataclass

import numpy as np

from drivers.mocap_frame import MocapFrame, RigidBody
from groundstation.errors import InputError
from sim_backend.world import BodyPose, World

_EPS = 1e-9


@dataclass(frozen=True)
class MocapConfig:
    """rate_hz: frames per sim second; position_noise_std m; rotation_noise_std rad; latency_s sim s;
    dropout_probability per body per frame; seed of the noise."""

    rate_hz: float = 120.0
    position_noise_std: float = 0.0005
    rotation_noise_std: float = 0.0
    latency_s: float = 0.0
    dropout_probability: float = 0.0
    seed: int = 0

    def __post_init__(self) -> None:
        checks = {
            "rate_hz": self.rate_hz > 0,
            "position_noise_std": self.position_noise_std >= 0,
            "rotation_noise_std": self.rotation_noise_std >= 0,
            "latency_s": self.latency_s >= 0,
            "dropout_probability": 0 <= self.dropout_probability <= 1,
        }
        for name, ok in checks.items():
            value = getattr(self, name)
            if not (isinstance(value, (int, float)) and math.isfinite(value) and ok):
                raise InputError(f"out of range or not a number: {value!r}", where=f"mocap.{name}")


def _quat_multiply(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Hamilton product of quaternions (x, y, z, w), batched over the leading dim: [n, 4] x [n, 4] -> [n, 4]."""
    ax, ay, az, aw = a.T
    bx, by, bz, bw = b.T
    return np.stack(
        [
            aw * bx + ax * bw + ay * bz - az * by,
            aw * by - ax * bz + ay * bw + az * bx,
            aw * bz + ax * by - ay * bx + az * bw,
            aw * bw - ax * bx - ay * by - az * bz,
        ],
        axis=-1,
    )


def _rotation_quaternions(rotvec: np.ndarray) -> np.ndarray:
    """Rotation vectors [n, 3] (rad) -> unit quaternions [n, 4] (x, y, z, w)."""
    angle = np.linalg.norm(rotvec, axis=-1, keepdims=True)
    half = 0.5 * angle
    scale = np.where(angle > 1e-12, np.sin(half) / np.maximum(angle, 1e-12), 0.5)
    return np.concatenate([rotvec * scale, np.cos(half)], axis=-1)


class MocapEmitter:
    """Turns the world's true poses into noisy motion-capture frames at `config.rate_hz` of sim time."""

    def __init__(self, config: MocapConfig | None = None) -> None:
        self.config = config or MocapConfig()
        self._rng = np.random.default_rng(self.config.seed)
        self._next_k: int | None = None
        self._frame = 0
        self._previous: tuple[float, dict[str, BodyPose]] | None = None
        self._pending: deque[tuple[float, MocapFrame]] = deque()
        self.dropouts = 0

    @property
    def frames_captured(self) -> int:
        return self._frame

    def poll(self, world: World) -> list[MocapFrame]:
        """Capture the frames due up to world.time and return those released by then (oldest first)."""
        now = world.time
        rate = self.config.rate_hz
        current = {b.name: b for b in world.rigid_bodies()}
        if self._next_k is None:
            self._next_k = math.ceil(now * rate - _EPS)
        while self._next_k / rate <= now + _EPS:
            t_capture = self._next_k / rate
            self._pending.append((t_capture + self.config.latency_s, self._capture(t_capture, now, current)))
            self._next_k += 1
        self._previous = (now, current)
        released = []
        while self._pending and self._pending[0][0] <= now + _EPS:
            released.append(self._pending.popleft()[1])
        return released

    def _true_poses(self, t: float, now: float, current: dict[str, BodyPose]) -> tuple[list[str], np.ndarray, np.ndarray]:
        names = list(current)
        pos = np.array([current[n].position for n in names], dtype=float).reshape(-1, 3)
        quat = np.array([current[n].quaternion for n in names], dtype=float).reshape(-1, 4)
        if self._previous is not None and self._previous[0] < t < now - _EPS:
            t_prev, previous = self._previous
            w = (t - t_prev) / (now - t_prev)
            for i, n in enumerate(names):
                if n in previous:
                    p0, q0 = np.array(previous[n].position), np.array(previous[n].quaternion)
                    if np.dot(q0, quat[i]) < 0:  # same rotation, other sign: interpolate the short way
                        q0 = -q0
                    pos[i] = (1 - w) * p0 + w * pos[i]
                    quat[i] = (1 - w) * q0 + w * quat[i]
            quat /= np.linalg.norm(quat, axis=-1, keepdims=True)
        return names, pos, quat

    def _capture(self, t: float, now: float, current: dict[str, BodyPose]) -> MocapFrame:
        c = self.config
        names, pos, quat = self._true_poses(t, now, current)
        n = len(names)
        if c.position_noise_std > 0:
            pos = pos + self._rng.normal(0.0, c.position_noise_std, size=(n, 3))
        if c.rotation_noise_std > 0:
            quat = _quat_multiply(quat, _rotation_quaternions(self._rng.normal(0.0, c.rotation_noise_std, size=(n, 3))))
        occluded = self._rng.random(n) < c.dropout_probability if c.dropout_probability > 0 else np.zeros(n, bool)
        self.dropouts += int(occluded.sum())
        bodies = tuple(
            RigidBody(name, None, None)
            if occluded[i]
            else RigidBody(name, tuple(float(v) for v in pos[i]), tuple(float(v) for v in quat[i]))  # type: ignore[arg-type]
            for i, name in enumerate(names)
        )
        frame = MocapFrame(self._frame, t, bodies)
        self._frame += 1
        return frame
