"""The motion-capture frame and its versioned payload: what any mocap source (the sim's emitter, or a
bridge from a real Vicon / OptiTrack / Qualisys system) puts on the bus for the tracker.

Payload v1 is UTF-8 JSON (see docs/radio_and_sim.md):

    {"v": 1, "frame": 1234, "t": 10.283333,
     "bodies": [{"name": "cf1", "p": [x, y, z], "q": [qx, qy, qz, qw], "occluded": false},
                {"name": "cf2", "p": null, "q": null, "occluded": true}]}

frame: capture counter, +1 per frame; t: capture time in seconds on the
source's clock (sim time for the sim); p: metres; q: unit quaternion. An
occluded body (a dropout) has no pose. `MocapFrame.decode` raises the bus's
PayloadError (groundstation.bus.codec) naming the field for a malformed or
wrong-version payload, so groundstation.bus.subscriber drops and counts it
like any other payload.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import orjson

from groundstation.bus.codec import MAX_MAGNITUDE, PayloadError, parse_json

PAYLOAD_VERSION = 1

Vec3 = tuple[float, float, float]
Quat = tuple[float, float, float, float]


@dataclass(frozen=True)
class RigidBody:
    """One body in a frame; position and quaternion are None when it is occluded."""

    name: str
    position: Vec3 | None
    quaternion: Quat | None

    @property
    def occluded(self) -> bool:
        return self.position is None


@dataclass(frozen=True)
class MocapFrame:
    """frame: capture counter; timestamp: capture time, s; bodies: every tracked body."""

    frame: int
    timestamp: float
    bodies: tuple[RigidBody, ...]

    def body(self, name: str) -> RigidBody | None:
        return next((b for b in self.bodies if b.name == name), None)

    def encode(self) -> bytes:
        """Payload v1 bytes (positions and quaternions to 1e-6)."""
        bodies = []
        for b in self.bodies:
            if b.occluded:
                bodies.append({"name": b.name, "p": None, "q": None, "occluded": True})
            else:
                if not all(map(math.isfinite, (*b.position, *b.quaternion))):  # type: ignore[misc]
                    raise ValueError(f"mocap frame {self.frame}: body {b.name!r} has a non-finite pose")
                bodies.append(
                    {
                        "name": b.name,
                        "p": [round(v, 6) for v in b.position],  # type: ignore[union-attr]
                        "q": [round(v, 6) for v in b.quaternion],  # type: ignore[union-attr]
                        "occluded": False,
                    }
                )
        doc = {"v": PAYLOAD_VERSION, "frame": self.frame, "t": round(self.timestamp, 9), "bodies": bodies}
        if not math.isfinite(self.timestamp):
            raise ValueError(f"mocap frame {self.frame}: non-finite timestamp {self.timestamp}")
        return orjson.dumps(doc)  # checked above: orjson would write NaN as null instead of refusing it

    @classmethod
    def decode(cls, payload: bytes | str) -> MocapFrame:
        """Payload v1 -> MocapFrame; PayloadError naming the field for malformed JSON, a wrong version or a bad field."""
        try:
            doc = parse_json(payload)
        except PayloadError as exc:
            raise _error("", exc.reason) from None
        if not isinstance(doc, dict):
            raise _error("", f"expected a JSON object, found {type(doc).__name__}")
        if doc.get("v") != PAYLOAD_VERSION or isinstance(doc.get("v"), bool):
            raise _error("v", f"unsupported payload version {doc.get('v')!r} (this reader knows {PAYLOAD_VERSION})")
        frame = doc.get("frame")
        if not isinstance(frame, int) or isinstance(frame, bool) or not 0 <= frame <= MAX_MAGNITUDE:
            raise _error("frame", f"expected a non-negative integer up to {MAX_MAGNITUDE:g}, found {frame!r}")
        t = doc.get("t")
        if not isinstance(t, (int, float)) or isinstance(t, bool) or not (math.isfinite(t) and 0 <= t <= MAX_MAGNITUDE):
            raise _error("t", f"expected a finite number of seconds 0-{MAX_MAGNITUDE:g}, found {t!r}")
        raw_bodies = doc.get("bodies")
        if not isinstance(raw_bodies, list):
            raise _error("bodies", f"expected a list, found {type(raw_bodies).__name__}")
        bodies = []
        names: dict[str, int] = {}
        for i, b in enumerate(raw_bodies):
            where = f"bodies[{i}]"
            if not isinstance(b, dict):
                raise _error(where, "expected an object")
            name = b.get("name")
            if not isinstance(name, str) or not name:
                raise _error(f"{where}.name", f"expected a non-empty string, found {name!r}")
            if name in names:  # one body per name: the tracker and the radio would each keep a different one
                raise _error(f"{where}.name", f"{name!r} is also bodies[{names[name]}]")
            names[name] = i
            occluded = b.get("occluded")
            if not isinstance(occluded, bool):
                raise _error(f"{where}.occluded", f"expected true or false, found {occluded!r}")
            if occluded:
                bodies.append(RigidBody(name, None, None))
                continue
            p, q = b.get("p"), b.get("q")
            if not _numbers(p, 3):
                raise _error(f"{where}.p",
                             f"expected [x, y, z] finite numbers within +-{MAX_MAGNITUDE:g} m, found {p!r}")
            if not _numbers(q, 4):
                raise _error(f"{where}.q", f"expected [qx, qy, qz, qw] finite numbers, found {q!r}")
            norm = math.sqrt(sum(v * v for v in q))
            if abs(norm - 1.0) > 1e-3:
                raise _error(f"{where}.q", f"expected a unit quaternion, found norm {norm:.6f}")
            position = (float(p[0]), float(p[1]), float(p[2]))
            bodies.append(RigidBody(name, position, (float(q[0]), float(q[1]), float(q[2]), float(q[3]))))
        return cls(frame, float(t), tuple(bodies))


def _numbers(value: object, n: int) -> bool:
    return (
        isinstance(value, list)
        and len(value) == n
        and all(isinstance(v, (int, float)) and not isinstance(v, bool) and math.isfinite(v) and abs(v) <= MAX_MAGNITUDE
                for v in value)
    )


def _error(field: str, reason: str) -> PayloadError:
    return PayloadError(f"mocap frame {field}: {reason}" if field else f"mocap frame: {reason}")
