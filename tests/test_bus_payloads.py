"""Every payload survives encode -> decode; every malformed byte string is a PayloadError naming the field."""

from __future__ import annotations

import json
import re

import numpy as np
import pytest

from groundstation.bus import payloads as P
from groundstation.bus.payloads import PAYLOAD_TYPES, Payload, PayloadError

rng = np.random.default_rng(0)


def _examples() -> dict[type[Payload], Payload]:
    state = P.DroneState(drone="cf1", stamp_s=12.5, frame_id=1500, position=rng.normal(size=3),
                         velocity=rng.normal(size=3), covariance=np.eye(6) * 1e-4, lost=False)
    link = P.LinkStats(drone="cf1", uri="radio://0/80/2M/E7E7E7E701", sent=100, acked=97, ack_rate=0.97,
                       latency_ms_mean=2.1, latency_ms_max=5.0)
    return {
        P.DroneState: state,
        P.DroneStates: P.DroneStates(stamp_s=12.5, frame_id=1500, states=[state]),
        P.Plan: P.Plan(drone="cf1", group="red", worker="w1", cycle=7, tick=70, stamp_s=7.0, dt_s=0.1,
                       trajectory=rng.normal(size=(16, 3)), covariance=np.tile(np.eye(3) * 0.01, (16, 1, 1)),
                       planner_hz=9.8),
        P.Setpoint: P.Setpoint(drone="cf1", cycle=7, tick=None, stamp_s=7.01, frame_id=840, frame_stamp_s=7.0,
                               position=[1, 2, 1], velocity=[0.1, 0, 0], acceleration=[0, 0, 0], yaw=0.0,
                               planning_ms=9.5, planning_cpu_ms=6.1),
        P.ObstacleTracks: P.ObstacleTracks(stamp_s=3.0, frame_id=360, tracks=[
            P.ObstacleTrack(id="entry", position=[-2, 0.5], velocity=[0, 0.8], covariance=np.eye(4) * 0.01, radius=0.2)]),
        P.WorkerAnnouncement: P.WorkerAnnouncement(worker="w1", host="lab-pc", pid=4242, capacity=4, device="cpu",
                                                   started_s=1.0, drones=["cf1", "cf2"]),
        P.WorkerRate: P.WorkerRate(worker="w1", cycle=42, planner_hz=10.01, drones=["cf1", "cf2"]),
        P.AssignmentRequest: P.AssignmentRequest(action="dispatch", drones=["cf1"], groups={"cf1": "red"}, epoch=3,
                                                 mission="crossing"),
        P.AssignmentReply: P.AssignmentReply(worker="w1", ok=True, drones=["cf1"], epoch=3, message=""),
        P.PatternUpdate: P.PatternUpdate(phase_index=1, phase_name="through-gate", stamp_s=20.0, groups={
            "default": P.GroupPattern(desc={"name": "triangle", "size": 3.5, "rotation": -90}, centre=[-4.5, 0],
                                      scale=1.0, agents=4, reference_agents=4, path=[[-4.5, 0], [4.5, 0]],
                                      speed=0.3, start_s=20.0)}),
        P.PhaseUpdate: P.PhaseUpdate(index=0, name="A", phases=4, started_s=3.0, trigger="converged"),
        P.MissionFile: P.MissionFile(name="demo", path="mission_files/demo.yaml", text="name: demo\n", sha256="ab" * 32),
        P.ClockTick: P.ClockTick(tick=10, t_s=1.0, dt_s=0.1),
        P.TickAck: P.TickAck(tick=10, source="radio", drones=["cf1", "cf2"]),
        P.SimTruth: P.SimTruth(tick=10, t_s=1.0, positions={"cf1": [0, 0, 1], "cf2": [1, 0, 1]}, crashed=["cf2"]),
        P.RadioStats: P.RadioStats(radio="radio://0/80/2M", stamp_s=5.0, window_s=1.0, packets_per_s=310.0,
                                   budget_used=0.31, links=[link], run_stages=[
                                       P.LatencyStage(stage="tracking", p50_ms=4.0, p95_ms=9.0)]),
        P.RadioCommand: P.RadioCommand(action="go_to", drones=["cf1"], stamp_s=2.0, position=[0, 0, 1], yaw=0.0,
                                       duration_s=2.0),
        P.Event: P.Event(kind="kill", stamp_s=7.5, source="sequencer", message="cf3 lands", drone="cf3",
                         data={"mode": "land"}),
        P.KillCommand: P.KillCommand(drones=["cf7"], mode="crash"),
        P.DronesCommand: P.DronesCommand(),
        P.AdvanceCommand: P.AdvanceCommand(wait_s=4.0),
        P.CommandReply: P.CommandReply(ok=False, message="no such drone: cf99"),
        P.StatusReport: P.StatusReport(mission="aero", phase="A", phase_index=0, stamp_s=9.0, coverage=0.93,
                                       uniformity=0.8, pattern_score=1.0, drones=[
                                           P.DroneStatus(name="cf1", state="flying", position=[0, 0, 1], alive=True,
                                                         planner_hz=10.0, latency_ms=12.0, worker="w1")],
                                       latency_stages=[P.LatencyStage(stage="planning", p50_ms=11.0, p95_ms=19.0,
                                                                      cpu_p50_ms=5.0, cpu_p95_ms=8.5)]),
    }


EXAMPLES = _examples()


def test_every_payload_type_has_an_example():
    assert set(EXAMPLES) == set(PAYLOAD_TYPES)


@pytest.mark.parametrize("payload", EXAMPLES.values(), ids=lambda p: type(p).__name__)
def test_round_trip(payload: Payload):
    data = payload.encode()
    back = type(payload).decode(data)
    assert back == payload
    assert back.encode() == data
    obj = json.loads(data)
    assert obj["v"] == type(payload).VERSION == back.v
    assert data == json.dumps(obj, separators=(",", ":")).encode()  # compact JSON


def test_arrays_are_read_only_float64_of_the_declared_shape():
    plan = P.Plan.decode(EXAMPLES[P.Plan].encode())
    assert plan.trajectory.dtype == np.float64 and plan.trajectory.shape == (16, 3)
    assert plan.covariance.shape == (16, 3, 3)
    with pytest.raises(ValueError):
        plan.trajectory[0, 0] = 1.0
    assert EXAMPLES[P.PatternUpdate].groups["default"].path.shape == (2, 2)
    static = P.GroupPattern(desc={"name": "A"}, centre=[0, 0], scale=1.0, agents=3, reference_agents=3, path=[],
                            speed=0.0, start_s=0.0)
    assert static.path.shape == (0, 2)


def _state_json(**changes) -> bytes:
    obj = json.loads(EXAMPLES[P.DroneState].encode())
    for key, value in changes.items():
        if value is KeyError:
            del obj[key]
        else:
            obj[key] = value
    return json.dumps(obj).encode()


@pytest.mark.parametrize("data, reason", [
    (b"", "not JSON"),
    (b"{\"v\": 1,", "not JSON"),
    (b"\xff\xfe", "not JSON"),
    (b"[1, 2]", "DroneState: expected a JSON object"),
    (_state_json(v=KeyError), "missing schema version 'v'"),
    (_state_json(v=2), "wrong schema version: expected v=1, found v=2"),
    (_state_json(v=True), "wrong schema version"),
    (_state_json(lost=KeyError), "DroneState: missing field 'lost'"),
    (_state_json(extra=1), "DroneState: unknown field 'extra'"),
    (_state_json(lost="no"), "DroneState.lost: expected true or false"),
    (_state_json(frame_id=1.5), "DroneState.frame_id: expected an integer"),
    (_state_json(stamp_s="soon"), "DroneState.stamp_s: expected a number"),
    (_state_json(drone=7), "DroneState.drone: expected a string"),
    (_state_json(position=[1, 2]), "DroneState.position: expected an array of shape (3,), found shape (2,)"),
    (_state_json(position=["1", 2, 3]), "DroneState.position: expected an array of numbers"),
    (_state_json(covariance=[[1, 2], [3]]), "DroneState.covariance: expected an array of shape (6, 6), found a ragged list"),
    (b'{"v": 1, "drone": "cf1", "stamp_s": NaN}', "NaN is not a number"),
])
def test_malformed_payloads_are_payload_errors(data: bytes, reason: str):
    with pytest.raises(PayloadError) as info:
        P.DroneState.decode(data)
    assert reason in info.value.reason


def test_nested_errors_name_the_full_field_path():
    obj = json.loads(EXAMPLES[P.RadioStats].encode())
    obj["links"][0]["ack_rate"] = "high"
    with pytest.raises(PayloadError, match=r"RadioStats\.links\[0\]\.ack_rate: expected a number"):
        P.RadioStats.decode(json.dumps(obj))
    obj = json.loads(EXAMPLES[P.StatusReport].encode())
    obj["latency_stages"][0]["cpu_p50_ms"] = "idle"
    with pytest.raises(PayloadError, match=r"StatusReport\.latency_stages\[0\]\.cpu_p50_ms: expected a number"):
        P.StatusReport.decode(json.dumps(obj))
    obj = json.loads(EXAMPLES[P.PatternUpdate].encode())
    obj["groups"]["default"]["path"] = [[0, 0, 0]]
    with pytest.raises(PayloadError, match=r"PatternUpdate\.groups\.default\.path: expected an array of shape \(N, 2\)"):
        P.PatternUpdate.decode(json.dumps(obj))


def test_literal_fields_refuse_other_values():
    obj = json.loads(EXAMPLES[P.KillCommand].encode())
    obj["mode"] = "explode"
    with pytest.raises(PayloadError, match=r"KillCommand\.mode: expected one of 'land', 'crash'"):
        P.KillCommand.decode(json.dumps(obj))
    with pytest.raises(PayloadError, match="Event.kind"):
        P.Event(kind="party", stamp_s=0.0, source="x", message="")
    obj = json.loads(EXAMPLES[P.RadioStats].encode())
    obj["run_stages"][0]["stage"] = "queueing"
    with pytest.raises(PayloadError, match=r"RadioStats\.run_stages\[0\]\.stage: expected one of 'tracking', "
                                           r"'planning', 'delivery'"):
        P.RadioStats.decode(json.dumps(obj))
    obj = json.loads(EXAMPLES[P.StatusReport].encode())
    obj["clock"] = "sundial"
    with pytest.raises(PayloadError, match=r"StatusReport\.clock: expected one of 'lockstep', 'realtime'"):
        P.StatusReport.decode(json.dumps(obj))


@pytest.mark.parametrize("field", ["planning_ms", "planning_cpu_ms"])
def test_a_setpoints_planning_time_must_be_a_number_or_null(field):
    obj = json.loads(EXAMPLES[P.Setpoint].encode())
    obj[field] = "fast"
    with pytest.raises(PayloadError, match=rf"Setpoint\.{field}: expected a number"):
        P.Setpoint.decode(json.dumps(obj))
    obj[field] = None
    assert getattr(P.Setpoint.decode(json.dumps(obj)), field) is None


def test_a_payload_owns_its_arrays():
    mine = np.zeros(3)
    setpoint = P.Setpoint(drone="cf1", cycle=0, tick=None, stamp_s=0.0, frame_id=0, frame_stamp_s=0.0,
                          position=mine, velocity=[0, 0, 0], acceleration=(0, 0, 0), yaw=0.0)
    mine[0] = 5.0
    assert setpoint.position[0] == 0.0
    assert setpoint.velocity.dtype == np.float64 and setpoint.acceleration.dtype == np.float64


def test_free_json_fields_refuse_non_finite_numbers_naming_the_path():
    with pytest.raises(PayloadError, match=r"Event.data.gaps\[1\]: expected a finite number"):
        P.Event(kind="watchdog", stamp_s=0.0, source="radio", message="", data={"gaps": [0.5, float("inf")]})
    event = P.Event(kind="watchdog", stamp_s=0.0, source="radio", message="",
                    data={"gaps": [0.5, 1], "who": {"cf1": None}})
    assert P.Event.decode(event.encode()) == event


def test_construction_validates_like_decoding():
    with pytest.raises(PayloadError, match="DroneState.position"):
        P.DroneState(drone="cf1", stamp_s=0.0, frame_id=0, position=[0, 0], velocity=[0, 0, 0],
                     covariance=np.eye(6), lost=False)
    with pytest.raises(PayloadError, match="finite"):
        P.Setpoint(drone="cf1", cycle=0, tick=None, stamp_s=0.0, frame_id=0, frame_stamp_s=0.0,
                   position=[np.nan, 0, 0], velocity=[0, 0, 0], acceleration=[0, 0, 0], yaw=0.0)
    with pytest.raises(PayloadError, match="Plan.covariance: expected 16 steps"):
        P.Plan(drone="cf1", group="g", worker="w1", cycle=0, tick=None, stamp_s=0.0, dt_s=0.1,
               trajectory=np.zeros((16, 3)),
               covariance=np.zeros((15, 3, 3)), planner_hz=10.0)


def test_optional_fields_may_be_omitted_or_null():
    cmd = P.RadioCommand.decode(b'{"v":1,"action":"land","drones":[],"stamp_s":1.0,"height":0.0}')
    assert cmd.height == 0.0 and cmd.duration_s is None and cmd.position is None
    status = json.loads(EXAMPLES[P.StatusReport].encode())
    status["coverage"] = None
    assert P.StatusReport.decode(json.dumps(status)).coverage is None


def test_status_report_carries_the_gs_status_json_fields():
    obj = json.loads(EXAMPLES[P.StatusReport].encode())
    assert {"mission", "phase", "coverage", "drones"} <= set(obj)
    assert {"name", "state", "position", "alive", "planner_hz", "latency_ms"} <= set(obj["drones"][0])


def test_any_value_nests_at_most_max_depth_levels():
    from groundstation.bus.codec import MAX_DEPTH

    deep = b"[" * 1000 + b"]" * 1000  # orjson parses it; walking it would exhaust Python's recursion limit
    with pytest.raises(PayloadError, match=rf"Event.data.a(\[0\])+: nested deeper than {MAX_DEPTH} levels"):
        P.Event.decode(b'{"v":1,"kind":"kill","stamp_s":0,"source":"s","message":"m","data":{"a":' + deep + b"}}")
    shallow = json.loads(EXAMPLES[P.Event].encode())
    shallow["data"] = {"a": json.loads("[" * (MAX_DEPTH - 1) + "]" * (MAX_DEPTH - 1))}
    assert P.Event.decode(json.dumps(shallow)).data == shallow["data"]


@pytest.mark.parametrize(("payload", "field", "value"), [
    (P.Setpoint, "position", [1e39, 0, 1]),  # overflowed the radio manager's float32 packet
    (P.Setpoint, "yaw", -1e300), (P.Plan, "stamp_s", 1e308),  # overflowed a plan's age in ticks
    (P.RadioCommand, "height", 1e39), (P.Event, "data", {"x": [1, 2e13]}),
    # integers too: a setpoint for tick 2**63 crashed gs radio (its events' stamps), and 2**64 overflows encoders
    (P.Setpoint, "tick", 2**63), (P.WorkerAnnouncement, "capacity", 10**13), (P.Event, "data", {"x": -(2**70)}),
])
def test_numbers_beyond_the_magnitude_bound_are_refused_naming_the_field(payload, field, value):
    obj = json.loads(EXAMPLES[payload].encode())
    obj[field] = value
    bound = r"expected (a number|numbers) within \+-1e\+12"
    with pytest.raises(PayloadError, match=rf"{payload.__name__}\.{field}.*: {bound}"):
        payload.decode(json.dumps(obj))


def _covariance_of(payload, obj):
    """The covariance field of an example payload's JSON: (the object holding it, its name)."""
    if payload is P.ObstacleTracks:
        return obj["tracks"][0], "tracks[0].covariance"
    return obj, "covariance"


@pytest.mark.parametrize("payload", [P.DroneState, P.Plan, P.ObstacleTracks])
def test_covariances_must_be_symmetric_and_positive_semi_definite(payload):
    obj = json.loads(EXAMPLES[payload].encode())
    holder, name = _covariance_of(payload, obj)
    cov = np.asarray(holder["covariance"])
    holder["covariance"] = (-np.abs(cov)).tolist()  # a receiver's Cholesky factor of it failed
    with pytest.raises(PayloadError, match=rf"{payload.__name__}\.{re.escape(name)}: expected positive semi-definite"):
        payload.decode(json.dumps(obj))
    skew = cov.copy()
    skew[..., 0, 1] += 1.0
    holder["covariance"] = skew.tolist()
    with pytest.raises(PayloadError, match=rf"{payload.__name__}\.{re.escape(name)}: expected symmetric"):
        payload.decode(json.dumps(obj))
    holder["covariance"] = np.zeros_like(cov).tolist()  # exact knowledge is a covariance too
    payload.decode(json.dumps(obj))


@pytest.mark.parametrize(("payload", "change", "words"), [
    (P.ClockTick, {"dt_s": 0.0}, r"ClockTick\.dt_s: expected a positive step"),
    (P.RadioCommand, {"duration_s": 0.0}, r"RadioCommand\.duration_s: expected a positive duration"),
    (P.RadioCommand, {"height": -0.5}, r"RadioCommand\.height: expected a height >= 0"),
])
def test_values_out_of_their_physical_range_are_refused(payload, change, words):
    obj = {**json.loads(EXAMPLES[payload].encode()), **change}
    with pytest.raises(PayloadError, match=words):
        payload.decode(json.dumps(obj))


@pytest.mark.parametrize(("change", "words"), [
    ({"scale": 0.0}, r"scale: expected a positive factor"), ({"speed": -1.0}, r"speed: expected a speed >= 0"),
    ({"reference_agents": 0}, r"agents: expected agents >= 0 and reference_agents >= 1"),
])
def test_a_group_pattern_out_of_range_is_refused(change, words):
    obj = json.loads(EXAMPLES[P.PatternUpdate].encode())
    obj["groups"]["default"].update(change)
    with pytest.raises(PayloadError, match=rf"PatternUpdate\.groups\.default\.{words}"):
        P.PatternUpdate.decode(json.dumps(obj))


def test_an_obstacle_radius_is_not_negative():
    obj = json.loads(EXAMPLES[P.ObstacleTracks].encode())
    obj["tracks"][0]["radius"] = -0.1
    with pytest.raises(PayloadError, match=r"ObstacleTracks\.tracks\[0\]\.radius: expected a radius >= 0"):
        P.ObstacleTracks.decode(json.dumps(obj))


def test_an_operator_command_waits_a_positive_while_at_most_ten_minutes():
    for bad in (0.0, -1.0, 601.0):
        with pytest.raises(PayloadError, match=r"DronesCommand\.wait_s: expected 0 < s <= 600"):
            P.DronesCommand(wait_s=bad)
    assert P.KillCommand(drones=["cf1"]).wait_s == P.COMMAND_WAIT_S
