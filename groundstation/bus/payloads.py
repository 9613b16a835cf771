"""The payload of every bus key: one versioned dataclass each (docs/bus.md lists key -> payload).

Units: metres, seconds, m/s, m/s^2, radians; covariances in the matching
squared units. Times called `*_s` are on the mission clock: sim time
(sim/clock t_s) in lockstep, Unix time in realtime.

    from groundstation.bus.payloads import DroneState, PayloadError
    data = DroneState(drone="cf1", stamp_s=0.1, frame_id=12, position=[0, 0, 1],
                      velocity=[0, 0, 0], covariance=np.eye(6) * 1e-4, lost=False).encode()
    state = DroneState.decode(data)          # PayloadError(reason) on anything malformed

Arrays are read-only float64 numpy arrays (copy before changing them).
Lists are tuples. mocap/frame and sim/air/<channel> are not here: their
codecs belong to sim_backend/mocap.py and the drivers' mock radio.
"""

from __future__ import annotations

import typing
from dataclasses import dataclass, field
from typing import Any, ClassVar, Literal

from groundstation.bus.codec import Payload, PayloadError, Record, array, check_covariance

__all__ = [
    "Payload", "PayloadError", "Record",
    "DroneState", "DroneStates", "Plan", "Setpoint", "ObstacleTrack", "ObstacleTracks",
    "WorkerAnnouncement", "WorkerRate", "AssignmentRequest", "AssignmentReply",
    "GroupPattern", "PatternUpdate", "PhaseUpdate", "MissionFile",
    "ClockTick", "TickAck", "SimTruth",
    "LinkStats", "LatencyStage", "LATENCY_STAGES", "RadioStats", "RadioCommand",
    "Event", "EVENT_KINDS", "OperatorCommand", "COMMAND_WAIT_S", "KillCommand", "DronesCommand", "AdvanceCommand",
    "CommandReply", "DroneStatus", "StatusReport",
    "PAYLOAD_TYPES",
]

_PAYLOAD = dict(frozen=True, kw_only=True, eq=False)


# --- the data path -------------------------------------------------------------------------------

@dataclass(**_PAYLOAD)
class DroneState(Payload):
    """swarm/<drone>/state, by the tracker: the estimate of one drone from motion capture.

    position [3] m, velocity [3] m/s, covariance [6, 6] of (x, y, z, vx, vy, vz);
    frame_id and stamp_s of the mocap frame the estimate is for (predicted to it
    when the drone was occluded in that frame); lost: no pose for the tracker's
    loss timeout (the estimate is then the last one, predicted on).
    """

    drone: str
    stamp_s: float
    frame_id: int
    position: array(3)
    velocity: array(3)
    covariance: array(6, 6)
    lost: bool

    def _check(self) -> None:
        check_covariance(self.covariance, "DroneState.covariance")


@dataclass(**_PAYLOAD)
class DroneStates(Payload):
    """swarm/states, by the tracker: every drone's DroneState at one mocap frame, in one message
    (Crazyswarm2's `poses` beside its per-drone topics).

    The ground station's own processes read this key: one message per frame instead of one per drone
    and frame, and a reader that plans at 10 Hz decodes only the newest. Each message holds every
    drone the tracker tracks, so the newest one alone is the whole picture.
    """

    stamp_s: float
    frame_id: int
    states: tuple[DroneState, ...]


@dataclass(**_PAYLOAD)
class Plan(Payload):
    """swarm/<group>/<drone>/plan, by the planner worker: what neighbours predict the drone from.

    trajectory [H+1, 3] m, index 0 = the state it planned from, step dt_s apart,
    starting at stamp_s; covariance [H+1, 3, 3] m^2 per step (paper eq:ukf_neighbor
    rolls it forward one step on the receiving side). worker: who planned it (in
    lockstep its stage of a tick follows from the name: groundstation.runtime.stages);
    cycle counts this worker's planning cycles for the drone; tick is the lockstep tick
    (None in realtime); planner_hz is the measured planning rate.
    """

    VERSION: ClassVar[int] = 2  # v2: worker

    drone: str
    group: str
    worker: str
    cycle: int
    tick: int | None
    stamp_s: float
    dt_s: float
    trajectory: array(None, 3)
    covariance: array(None, 3, 3)
    planner_hz: float

    def _check(self) -> None:
        if self.trajectory.shape[0] < 1 or self.covariance.shape[0] != self.trajectory.shape[0]:
            raise PayloadError(f"Plan.covariance: expected {self.trajectory.shape[0]} steps like trajectory "
                               f"(and at least 1), found {self.covariance.shape[0]}")
        if self.dt_s <= 0:
            raise PayloadError(f"Plan.dt_s: expected a positive step, found {self.dt_s}")
        check_covariance(self.covariance, "Plan.covariance")


@dataclass(**_PAYLOAD)
class Setpoint(Payload):
    """swarm/<drone>/setpoint, by the planner worker, for the radio manager (CRTP full-state setpoint).

    position [3] m, velocity [3] m/s, acceleration [3] m/s^2, yaw rad. frame_id and
    frame_stamp_s name the mocap frame the plan started from: the setpoint's
    arrival at the drone minus frame_stamp_s is the mocap-to-drone latency. tick:
    the lockstep tick it answers (None in realtime). stamp_s: when the cycle that
    made it read the states (lockstep: the tick's time; realtime: Unix time).
    planning_ms (realtime; None in lockstep): wall time from that read to this
    setpoint (the problem, GRF-MPPI, the setpoint). The radio manager splits the
    latency into its stages with the two (LatencyStage). planning_cpu_ms
    (realtime): the CPU time the planning thread had in those planning_ms; the
    rest it waited for a core (or, on a GPU, for the device).
    """

    VERSION: ClassVar[int] = 3  # v2: planning_ms; v3: planning_cpu_ms

    drone: str
    cycle: int
    tick: int | None
    stamp_s: float
    frame_id: int
    frame_stamp_s: float
    position: array(3)
    velocity: array(3)
    acceleration: array(3)
    yaw: float
    planning_ms: float | None = None
    planning_cpu_ms: float | None = None


@dataclass(**_PAYLOAD)
class ObstacleTrack(Record):
    """One tracked obstacle: position [2] m, velocity [2] m/s, covariance [4, 4] of (x, y, vx, vy), radius m."""

    id: str
    position: array(2)
    velocity: array(2)
    covariance: array(4, 4)
    radius: float

    def _check(self) -> None:
        if self.radius < 0:
            raise PayloadError(f"ObstacleTrack.radius: expected a radius >= 0 m, found {self.radius}")
        check_covariance(self.covariance, "ObstacleTrack.covariance")


@dataclass(**_PAYLOAD)
class ObstacleTracks(Payload):
    """obstacles/tracks, by the tracker: every obstacle seen on motion capture (constant-velocity UKF).

    Planners predict each over their horizon with groundstation.prediction (eq:ukf_obstacle).
    """

    stamp_s: float
    frame_id: int
    tracks: tuple[ObstacleTrack, ...]


# --- workers and dispatch ------------------------------------------------------------------------

@dataclass(**_PAYLOAD)
class WorkerAnnouncement(Payload):
    """The reply of a worker's queryable gs/workers/<worker> (next to its liveliness token there).

    capacity: how many drones it will plan; device: "cpu" or "cuda:0"; drones: those it plans now.
    """

    worker: str
    host: str
    pid: int
    capacity: int
    device: str
    started_s: float
    drones: tuple[str, ...]


@dataclass(**_PAYLOAD)
class WorkerRate(Payload):
    """On gs/workers/<worker>/rate, twice a second of wall time while the worker plans: planner_hz, its cycle
    rate over its last cycles (every drone it plans is planned once a cycle), at its cycle `cycle`, for `drones`.

    The rate the sequencer reports (gs status, the summary): a few small messages a second instead of every plan.
    """

    worker: str
    cycle: int
    planner_hz: float
    drones: tuple[str, ...]


@dataclass(**_PAYLOAD)
class AssignmentRequest(Payload):
    """The query payload on gs/assign/<worker>, from the sequencer.

    dispatch: plan these drones too; revoke: stop planning them (and drop their
    swarm/alive tokens); land: keep planning them (they have left the swarm)
    holding where they are while they descend, so that they still avoid the
    others; query: change nothing, report. groups maps each named
    drone to its group (dispatch only). epoch increases with every assignment the
    sequencer makes, so a worker can refuse a stale one. mission: the mission
    name, which the worker checks against the mission it loaded.
    """

    action: Literal["dispatch", "revoke", "land", "query"]
    drones: tuple[str, ...]
    groups: dict[str, str]
    epoch: int
    mission: str

    def _check(self) -> None:
        if len(set(self.drones)) != len(self.drones):  # ["cf1"] * 4 filled a worker's capacity with one drone
            raise PayloadError(f"AssignmentRequest.drones: expected distinct drones, found {list(self.drones)}")


@dataclass(**_PAYLOAD)
class AssignmentReply(Payload):
    """The worker's reply to an AssignmentRequest: ok, the drones it plans after it, and why not if not ok."""

    worker: str
    ok: bool
    drones: tuple[str, ...]
    epoch: int
    message: str


# --- mission state -------------------------------------------------------------------------------

@dataclass(**_PAYLOAD)
class GroupPattern(Record):
    """The pattern one group forms now.

    desc: the pattern description (groundstation.patterns.build_pattern format),
    already sized for reference_agents; centre [2] m where it sits; scale: the
    elastic factor s = sqrt(agents / reference_agents) to apply about the centre;
    a moving pattern follows path [M, 2] m (M = 0 when static) at speed m/s from start_s.
    height: the height m the group's drones fly at (None: the mission's takeoff height);
    workers move their setpoints' z towards it at the landing speed (a planned descent).
    """

    desc: dict[str, Any]
    centre: array(2)
    scale: float
    agents: int
    reference_agents: int
    path: array(None, 2)
    speed: float
    start_s: float
    height: float | None = None

    def _check(self) -> None:
        if self.scale <= 0:
            raise PayloadError(f"GroupPattern.scale: expected a positive factor, found {self.scale}")
        if self.speed < 0:
            raise PayloadError(f"GroupPattern.speed: expected a speed >= 0 m/s, found {self.speed}")
        if self.agents < 0 or self.reference_agents < 1:
            raise PayloadError(f"GroupPattern.agents: expected agents >= 0 and reference_agents >= 1, found "
                               f"{self.agents} and {self.reference_agents}")


@dataclass(**_PAYLOAD)
class PatternUpdate(Payload):
    """mission/pattern, by the sequencer, on every change (phase, loss of agents): group name -> GroupPattern."""

    phase_index: int
    phase_name: str
    stamp_s: float
    groups: dict[str, GroupPattern]


@dataclass(**_PAYLOAD)
class PhaseUpdate(Payload):
    """mission/phase, by the sequencer, when a phase starts: index of phases (0-based), its trigger type."""

    index: int
    name: str
    phases: int
    started_s: float
    trigger: Literal["converged", "timeout", "waypoint", "operator"]


@dataclass(**_PAYLOAD)
class MissionFile(Payload):
    """The reply of the sequencer's queryable mission/file: the mission text, so remote workers need no copy."""

    name: str
    path: str
    text: str
    sha256: str


# --- lockstep clock and sim ----------------------------------------------------------------------

@dataclass(**_PAYLOAD)
class ClockTick(Payload):
    """sim/clock, by the sim in lockstep: tick k covers sim time [t_s, t_s + dt_s)."""

    tick: int
    t_s: float
    dt_s: float

    def _check(self) -> None:
        if self.dt_s <= 0:
            raise PayloadError(f"ClockTick.dt_s: expected a positive step, found {self.dt_s}")


@dataclass(**_PAYLOAD)
class TickAck(Payload):
    """radio/ack (source "radio") and sequencer/ack (source "sequencer"): answers to lockstep tick `tick`.

    Radio: once per tick, after that tick's sim/air packets (external poses included): drones
    whose setpoint for `tick` it has handled (on air, or held back by its flight rules);
    commands: how many radio/cmd tagged with `tick` it has put on air. Sequencer: it is done with `tick`; commands: how many radio/cmd
    it tagged with `tick` (the sim waits until the radio acknowledged as many); drones: the drones in the swarm after its
    step, in mission order (planned by a living worker, flying or descending), which lockstep workers plan `tick` with.
    """

    VERSION: ClassVar[int] = 2  # v2: the sequencer's drones

    tick: int
    source: str
    drones: tuple[str, ...]
    commands: int = 0


@dataclass(**_PAYLOAD)
class SimTruth(Payload):
    """sim/truth, by the sim: true positions [3] m per drone and who has crashed (for the run summary only)."""

    tick: int
    t_s: float
    positions: dict[str, array(3)]
    crashed: tuple[str, ...]


# --- radio ---------------------------------------------------------------------------------------

@dataclass(**_PAYLOAD)
class LinkStats(Record):
    """One drone's link over the last window: packets sent and acknowledged, ack rate, latency.

    acked, ack_rate and latency_ms_* (send to arrival) are None where the driver cannot observe
    them (cflib) or nothing was sent. setpoints: setpoints forwarded; suppressed: setpoints held
    back (during a high-level takeoff / go_to, after a land); fenced: setpoints outside the arena,
    sent held at its edge (groundstation.radio.geofence). frame_latency_ms_*: mocap frame the
    setpoint was planned from -> its arrival at the drone (cflib: its send), mission-clock ms.
    refused: packets the link refused in the window (the radio's packet budget spent, cflib's send
    queue full); errors: link errors the driver reported since the start (cflib: packets lost, a
    refused datagram, an unplugged dongle; the mocked radio has none), last_error the newest one's.
    """

    drone: str
    uri: str
    sent: int
    acked: int | None
    ack_rate: float | None
    latency_ms_mean: float | None
    latency_ms_max: float | None
    setpoints: int = 0
    suppressed: int = 0
    fenced: int = 0
    frame_latency_ms_p50: float | None = None
    frame_latency_ms_p95: float | None = None
    refused: int = 0
    errors: int = 0
    last_error: str | None = None


LatencyStageName = Literal["tracking", "planning", "delivery"]
LATENCY_STAGES: tuple[str, ...] = typing.get_args(LatencyStageName)  # in the latency's order


@dataclass(**_PAYLOAD)
class LatencyStage(Record):
    """One stage of the mocap-frame-to-drone latency over the run, ms: p50 and p95 of its samples.

    stage: "tracking" (frame -> the worker's cycle reading the state: the tracker, the snapshot's way to the
    worker, the wait for the cycle), "planning" (-> the setpoint built: Setpoint.planning_ms) or "delivery" (->
    its arrival at the drone: the bus to the radio manager, its queue, the air). Realtime setpoints only.
    cpu_p50_ms, cpu_p95_ms: planning only, the CPU time of the worker's planning thread in the stage
    (Setpoint.planning_cpu_ms); the rest of the stage it waited for a core. None for the other stages.
    """

    stage: LatencyStageName
    p50_ms: float
    p95_ms: float
    cpu_p50_ms: float | None = None
    cpu_p95_ms: float | None = None

    def text(self) -> str:
        """'planning 22.8 / 38.9 (computing 9.7 / 14.2)': p50 / p95 ms, and the CPU time's where known."""
        computing = "" if self.cpu_p50_ms is None or self.cpu_p95_ms is None else \
            f" (computing {self.cpu_p50_ms:.1f} / {self.cpu_p95_ms:.1f})"
        return f"{self.stage} {self.p50_ms:.1f} / {self.p95_ms:.1f}{computing}"

    def figures(self) -> dict[str, float]:
        """{"p50", "p95"} ms, with "cpu_p50" and "cpu_p95" where known: the summary's and gs status's form."""
        out = {"p50": self.p50_ms, "p95": self.p95_ms}
        if self.cpu_p50_ms is not None and self.cpu_p95_ms is not None:
            out.update(cpu_p50=self.cpu_p50_ms, cpu_p95=self.cpu_p95_ms)
        return out


@dataclass(**_PAYLOAD)
class RadioStats(Payload):
    """radio/stats, by the radio manager, once per window_s for each radio (e.g. "radio://0/80/2M").

    packets_per_s and budget_used (fraction of the radio's packet budget) are
    for the radio; links per drone. Crazyswarm2 warns below 0.9 ack rate and
    above 10 ms unicast latency (shared/CRAZYFLIE-NOTES.md). frame_latency_ms_*:
    mocap frame -> setpoint at the drone over this radio's links in the window;
    run_frame_latency_ms_*: the same over every drone of the radio manager since
    it started (the run summary's numbers), and run_stages the same split into
    its stages (LatencyStage; empty in lockstep and before the first realtime
    setpoint). dropped_payloads: malformed payloads the radio manager has
    dropped since it started (every key).
    """

    VERSION: ClassVar[int] = 5  # v2: run_stages; v3: their planning CPU (LatencyStage.cpu_*); v4: LinkStats.fenced;
    # v5: LinkStats.refused, errors, last_error

    radio: str
    stamp_s: float
    window_s: float
    packets_per_s: float
    budget_used: float
    links: tuple[LinkStats, ...]
    frame_latency_ms_p50: float | None = None
    frame_latency_ms_p95: float | None = None
    run_frame_latency_ms_p50: float | None = None
    run_frame_latency_ms_p95: float | None = None
    run_stages: tuple[LatencyStage, ...] = ()
    dropped_payloads: int = 0


@dataclass(**_PAYLOAD)
class RadioCommand(Payload):
    """radio/cmd, by the sequencer: high-level commands. drones empty = every drone (a broadcast).

    takeoff / land: height m, duration_s; go_to: position [3] m, yaw rad,
    duration_s; stop: stop the high-level commander; emergency: cut the motors.
    tick: in lockstep, the tick during which it was issued; the radio manager
    acknowledges it on radio/ack (TickAck.commands) after its packets went on air.
    """

    action: Literal["takeoff", "land", "go_to", "stop", "emergency"]
    drones: tuple[str, ...]
    stamp_s: float
    height: float | None = None
    duration_s: float | None = None
    position: array(3) | None = None
    yaw: float | None = None
    tick: int | None = None

    def _check(self) -> None:
        if self.duration_s is not None and self.duration_s <= 0:
            raise PayloadError(f"RadioCommand.duration_s: expected a positive duration, found {self.duration_s}")
        if self.height is not None and self.height < 0:
            raise PayloadError(f"RadioCommand.height: expected a height >= 0 m, found {self.height}")


# --- operator side -------------------------------------------------------------------------------

EventKind = Literal["phase_started", "phase_ended", "kill", "land", "crash", "emergency", "watchdog", "tracking_lost",
                    "tracking_regained", "worker_joined", "worker_lost", "redispatch", "drone_lost", "planner_slow",
                    "tick_timeout", "geofence", "workers_missing", "link_error", "mission_completed"]
EVENT_KINDS: tuple[str, ...] = typing.get_args(EventKind)


@dataclass(**_PAYLOAD)
class Event(Payload):
    """gs/events, by anyone: something an operator should see. drone: who it concerns (None: the mission).

    data: kind-specific details (e.g. {"coverage": 0.97} for phase_ended).
    """

    kind: EventKind
    stamp_s: float
    source: str
    message: str
    drone: str | None = None
    data: dict[str, Any] = field(default_factory=dict)


COMMAND_WAIT_S = 10.0  # how long an operator command waits for the sequencer's main loop unless it says


@dataclass(**_PAYLOAD)
class OperatorCommand(Payload):
    """What every gs/cmd/* query but status carries. wait_s: how long its asker waits for the reply; a command
    the sequencer's main loop has not taken by then (in lockstep it takes commands while a tick is open) is dropped
    with a reply that says so, never carried out after its asker was told it failed."""

    wait_s: float = COMMAND_WAIT_S

    def _check(self) -> None:
        if not 0 < self.wait_s <= 600:
            raise PayloadError(f"{type(self).__name__}.wait_s: expected 0 < s <= 600, found {self.wait_s}")


@dataclass(**_PAYLOAD)
class KillCommand(OperatorCommand):
    """The query payload of gs/cmd/kill: remove these drones, landing them (land) or as a crash (crash).

    wait_s (every gs/cmd/* request but status): how long the asker waits for the reply; the sequencer drops a
    command its main loop has not taken by then, with a reply that says so, and never carries it out later.
    """

    VERSION: ClassVar[int] = 2  # v2: wait_s

    drones: tuple[str, ...]
    mode: Literal["land", "crash"] = "land"


@dataclass(**_PAYLOAD)
class DronesCommand(OperatorCommand):
    """The query payload of gs/cmd/land and gs/cmd/emergency: these drones; empty = all of them. wait_s: as in
    KillCommand."""

    VERSION: ClassVar[int] = 2  # v2: wait_s

    drones: tuple[str, ...] = ()


@dataclass(**_PAYLOAD)
class AdvanceCommand(OperatorCommand):
    """The query payload of gs/cmd/advance: end the running phase (one whose trigger is operator). wait_s: as in
    KillCommand."""


@dataclass(**_PAYLOAD)
class CommandReply(Payload):
    """The reply to every gs/cmd/* query but status: ok, a message for the operator, the drones it acted on."""

    ok: bool
    message: str
    drones: tuple[str, ...] = ()


@dataclass(**_PAYLOAD)
class DroneStatus(Record):
    """One drone in a StatusReport; the field names are those of `gs status --json` (shared/DESIGN.md).

    ack_rate: its link's over the radio manager's last window (None: not observed, as with cflib, or nothing
    sent); link_errors: the errors its link's driver has reported since the radio manager started.
    """

    name: str
    state: str
    position: array(3)
    alive: bool
    planner_hz: float | None
    latency_ms: float | None
    worker: str | None = None
    ack_rate: float | None = None
    link_errors: int = 0


@dataclass(**_PAYLOAD)
class StatusReport(Payload):
    """gs/status (published by the sequencer about once a second) and the reply to gs/cmd/status.

    coverage, uniformity and pattern_score are of the current phase (None before the first);
    latency_stages: the run's latency split by stage so far (RadioStats.run_stages; empty in lockstep);
    clock: the run's clock mode, which the rates and latencies are read by (the run summary's `clock`);
    tick_timeouts: lockstep ticks that went on without every answer so far (the run summary's count);
    geofence_holds: excursions of a drone's setpoints out of the arena so far (the run summary's geofence count).
    """

    VERSION: ClassVar[int] = 7  # v2: latency_stages; v3: their planning CPU (LatencyStage.cpu_*); v4: clock;
    # v5: tick_timeouts; v6: geofence_holds; v7: DroneStatus.ack_rate, link_errors

    mission: str
    phase: str | None
    phase_index: int | None
    stamp_s: float
    coverage: float | None
    uniformity: float | None
    pattern_score: float | None
    drones: tuple[DroneStatus, ...]
    latency_stages: tuple[LatencyStage, ...] = ()
    clock: Literal["lockstep", "realtime"] = "realtime"
    tick_timeouts: int = 0
    geofence_holds: int = 0

    def _check(self) -> None:
        for name in ("tick_timeouts", "geofence_holds"):
            if getattr(self, name) < 0:
                raise PayloadError(f"StatusReport.{name}: expected a count >= 0, found {getattr(self, name)}")


PAYLOAD_TYPES: tuple[type[Payload], ...] = (
    DroneState, DroneStates, Plan, Setpoint, ObstacleTracks, WorkerAnnouncement, WorkerRate, AssignmentRequest,
    AssignmentReply, PatternUpdate, PhaseUpdate, MissionFile, ClockTick, TickAck, SimTruth, RadioStats, RadioCommand,
    Event, KillCommand, DronesCommand, AdvanceCommand, CommandReply, StatusReport,
)
