"""Every zenoh key expression of the ground station, in one place.

docs/bus.md gives, for each key, its payload (groundstation.bus.payloads), who
publishes and who subscribes, and its QoS (groundstation.bus.qos).

Names that become key chunks (drones, groups, workers) must match NAME_PATTERN
and must not be a reserved word: a drone called "alive" would make
swarm/alive/<id> and swarm/<id>/state collide. The mission schema applies the
same rule, so names from a valid mission always make valid keys.
"""

from __future__ import annotations

import re

NAME_PATTERN = r"[A-Za-z][A-Za-z0-9_-]{0,62}"
RESERVED_NAMES = frozenset({"alive", "state", "plan", "setpoint"})  # the fixed chunks under swarm/
_NAME_RE = re.compile(NAME_PATTERN)

# Data path (docs/bus.md "The data path").
MOCAP_FRAME = "mocap/frame"          # sim mocap emitter / real mocap bridge -> tracker; codec: sim_backend/mocap.py
STATES = "swarm/states"               # tracker -> workers, sequencer, dashboard: every drone's state of a frame
ALL_STATES = "swarm/*/state"
ALL_PLANS = "swarm/*/*/plan"
ALL_SETPOINTS = "swarm/*/setpoint"
OBSTACLE_TRACKS = "obstacles/tracks"
ALL_GROUP_OBSTACLE_TRACKS = "obstacles/*/tracks"   # per group: obstacles + the drones of other groups

# Liveliness tokens (not pub/sub keys: declared with session.liveliness()).
ALL_ALIVE = "swarm/alive/*"
ALL_WORKERS = "gs/workers/*"
ALL_PROCESSES = "gs/alive/*"         # one token per runtime process: sim, radio, tracker, sequencer, ...

# Worker reports (pub/sub, under each worker's token key).
ALL_WORKER_RATES = "gs/workers/*/rate"

# Mission state, published by the sequencer.
MISSION_PATTERN = "mission/pattern"
MISSION_PHASE = "mission/phase"
MISSION_FILE = "mission/file"        # queryable: the mission text, for workers on other hosts

# Lockstep clock (docs/bus.md "Lockstep").
SIM_CLOCK = "sim/clock"
RADIO_ACK = "radio/ack"
SEQUENCER_ACK = "sequencer/ack"
SIM_TRUTH = "sim/truth"              # true positions: for the run summary only, never read by a planner
ALL_AIR = "sim/air/*"

# Radio manager.
RADIO_STATS = "radio/stats"
RADIO_CMD = "radio/cmd"

# Operator side.
EVENTS = "gs/events"
STATUS = "gs/status"
CMD_KILL = "gs/cmd/kill"
CMD_LAND = "gs/cmd/land"
CMD_EMERGENCY = "gs/cmd/emergency"
CMD_STATUS = "gs/cmd/status"
CMD_ADVANCE = "gs/cmd/advance"
COMMANDS = (CMD_KILL, CMD_LAND, CMD_EMERGENCY, CMD_STATUS, CMD_ADVANCE)

DEFAULT_GROUP = "default"


def check_name(name: str, what: str = "name") -> str:
    """`name` if it can be one key chunk (NAME_PATTERN, not reserved); ValueError naming `what` otherwise."""
    if not isinstance(name, str) or not _NAME_RE.fullmatch(name):
        raise ValueError(f"{what} {name!r} is not a name the bus can carry: expected a letter, then letters, digits, "
                         "'_' or '-' (at most 63)")
    if name in RESERVED_NAMES:
        raise ValueError(f"{what} {name!r} is reserved (it is a fixed chunk of the bus keys)")
    return name


def state(drone: str) -> str:
    """swarm/<drone>/state: the tracker's estimate of one drone (payload DroneState)."""
    return f"swarm/{check_name(drone, 'drone')}/state"


def plan(group: str, drone: str) -> str:
    """swarm/<group>/<drone>/plan: the drone's predicted trajectory; only its group reads it (payload Plan)."""
    return f"swarm/{check_name(group, 'group')}/{check_name(drone, 'drone')}/plan"


def group_plans(group: str) -> str:
    """swarm/<group>/*/plan: what a worker of `group` subscribes to; other groups' plans never match."""
    return f"swarm/{check_name(group, 'group')}/*/plan"


def setpoint(drone: str) -> str:
    """swarm/<drone>/setpoint: the worker's command for one drone (payload Setpoint)."""
    return f"swarm/{check_name(drone, 'drone')}/setpoint"


def alive(drone: str) -> str:
    """swarm/alive/<drone>: liveliness token held by the worker that plans the drone."""
    return f"swarm/alive/{check_name(drone, 'drone')}"


def worker(worker_id: str) -> str:
    """gs/workers/<worker>: the worker's liveliness token and the queryable answering its WorkerAnnouncement."""
    return f"gs/workers/{check_name(worker_id, 'worker')}"


def worker_rate(worker_id: str) -> str:
    """gs/workers/<worker>/rate: the worker's measured planning rate and the drones it plans (payload WorkerRate)."""
    return f"gs/workers/{check_name(worker_id, 'worker')}/rate"


def assignment(worker_id: str) -> str:
    """gs/assign/<worker>: the worker's queryable taking AssignmentRequest (dispatch, revoke, query)."""
    return f"gs/assign/{check_name(worker_id, 'worker')}"


def group_obstacle_tracks(group: str) -> str:
    """obstacles/<group>/tracks: what `group` must avoid: every obstacle and every drone of another group."""
    return f"obstacles/{check_name(group, 'group')}/tracks"


def process_alive(name: str) -> str:
    """gs/alive/<process>: liveliness token of a runtime process ("sim", "radio", "tracker", "sequencer", ...)."""
    return f"gs/alive/{check_name(name, 'process')}"


def launch_kill(worker_id: str) -> str:
    """gs/launch/kill/<worker>: queryable of `gs launch` (no request payload, reply CommandReply): SIGKILL that
    worker's process, as a crash (gs kill --crash, events with mode crash). The launcher knows the kill is intended."""
    return f"gs/launch/kill/{check_name(worker_id, 'worker')}"


def air(channel: int) -> str:
    """sim/air/<channel>: CRTP packets on one radio channel between the mock radio and the sim (codec: drivers)."""
    if isinstance(channel, bool) or not isinstance(channel, int) or not 0 <= channel <= 125:
        raise ValueError(f"radio channel must be an integer 0..125, found {channel!r}")
    return f"sim/air/{channel}"


def _chunks(key: str, template: str) -> tuple[str, ...]:
    """The chunks of `key` that stand where `template` has '*' (ValueError if the key does not fit it)."""
    got, want = str(key).split("/"), template.split("/")
    if len(got) != len(want) or any(w != "*" and g != w for g, w in zip(got, want)):
        raise ValueError(f"key {key!r} is not of the form {template!r}")
    return tuple(g for g, w in zip(got, want) if w == "*")


def drone_of_state(key: str) -> str:
    """'swarm/cf3/state' -> 'cf3'."""
    return _chunks(key, ALL_STATES)[0]


def drone_of_setpoint(key: str) -> str:
    """'swarm/cf3/setpoint' -> 'cf3'."""
    return _chunks(key, ALL_SETPOINTS)[0]


def owner_of_plan(key: str) -> tuple[str, str]:
    """'swarm/red/cf3/plan' -> ('red', 'cf3')."""
    group, drone = _chunks(key, ALL_PLANS)
    return group, drone


def drone_of_alive(key: str) -> str:
    """'swarm/alive/cf3' -> 'cf3'."""
    return _chunks(key, ALL_ALIVE)[0]


def worker_of(key: str) -> str:
    """'gs/workers/w1', 'gs/assign/w1' or 'gs/launch/kill/w1' -> 'w1'."""
    if str(key).startswith("gs/assign/"):
        return _chunks(key, "gs/assign/*")[0]
    if str(key).startswith("gs/launch/kill/"):
        return _chunks(key, "gs/launch/kill/*")[0]
    return _chunks(key, ALL_WORKERS)[0]


def group_of_obstacle_tracks(key: str) -> str:
    """'obstacles/red/tracks' -> 'red'."""
    return _chunks(key, ALL_GROUP_OBSTACLE_TRACKS)[0]


def process_of(key: str) -> str:
    """'gs/alive/radio' -> 'radio'."""
    return _chunks(key, ALL_PROCESSES)[0]


def channel_of_air(key: str) -> int:
    """'sim/air/80' -> 80."""
    return int(_chunks(key, ALL_AIR)[0])
