"""`gs worker` on a real zenoh bus: announcement, dispatch / revoke / refusals, liveliness, a lockstep tick answered
(setpoints, plans and the worker's rate report)."""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import threading
from pathlib import Path

import numpy as np
import pytest

from groundstation.bus import keys
from groundstation.bus.payloads import (AssignmentReply, AssignmentRequest, ClockTick, DroneState, DroneStates, Plan,
                                        Setpoint, TickAck, WorkerAnnouncement, WorkerRate)
from groundstation.bus.qos import qos
from groundstation.bus.query import call
from groundstation.bus.session import close_quietly, free_tcp_port, open_session
from groundstation.bus.subscriber import LivelinessWatcher, subscribe
from groundstation.mission import load_mission
from groundstation.runtime.formation import pattern_update
from groundstation.runtime.stages import stage

pytestmark = pytest.mark.e2e
MISSION = "mission_files/demo.yaml"
START_S = 120.0  # a loaded 2-core machine imports torch slowly


@pytest.fixture
def hub():
    endpoint = f"tcp/127.0.0.1:{free_tcp_port()}"
    session = open_session(listen=[endpoint])
    yield session, endpoint
    close_quietly(session)


def _request(action: str, drones, epoch: int, mission: str = "demo") -> AssignmentRequest:
    return AssignmentRequest(action=action, drones=tuple(drones), groups={d: "default" for d in drones}, epoch=epoch,
                             mission=mission)


def test_worker_takes_assignments_holds_tokens_and_answers_ticks(hub):
    session, endpoint = hub
    workers = LivelinessWatcher(session, keys.ALL_WORKERS)
    alive = LivelinessWatcher(session, keys.ALL_ALIVE)
    setpoints: list[Setpoint] = []
    plans: list[Plan] = []
    rates: list[WorkerRate] = []
    arrived = threading.Condition()

    def keep(store):
        def on(_key, payload):
            with arrived:
                store.append(payload)
                arrived.notify_all()
        return on

    subs = [subscribe(session, keys.ALL_SETPOINTS, Setpoint, keep(setpoints)),
            subscribe(session, keys.ALL_PLANS, Plan, keep(plans)),
            subscribe(session, keys.ALL_WORKER_RATES, WorkerRate, keep(rates))]
    process = subprocess.Popen([sys.executable, "-m", "groundstation.cli.main", "worker", "--mission", MISSION,
                                "--worker-id", "wt", "--workers-per-process", "2", "--samples", "16", "--horizon", "5",
                                "--connect", endpoint], stdout=subprocess.PIPE, stderr=subprocess.STDOUT)
    try:
        assert workers.wait_for(lambda up: keys.worker("wt") in up, START_S), "the worker never announced itself"
        (answer,) = call(session, keys.worker("wt"), None, WorkerAnnouncement, timeout=5.0)
        assert answer.reply.capacity == 2 and answer.reply.drones == () and answer.reply.pid == process.pid

        def ask(request: AssignmentRequest) -> AssignmentReply:
            (a,) = call(session, keys.assignment("wt"), request, AssignmentReply, timeout=5.0)
            return a.reply

        assert ask(_request("dispatch", ["cf1", "cf2"], 1)).drones == ("cf1", "cf2")
        assert not ask(_request("dispatch", ["cf3"], 2)).ok  # over capacity
        assert not ask(_request("dispatch", ["cf3"], 2, mission="aero")).ok  # another mission
        assert not ask(_request("revoke", ["cf1"], 0)).ok  # stale epoch
        assert ask(_request("query", [], 0)).drones == ("cf1", "cf2")

        mission = load_mission(MISSION)
        lockstep = dict(lockstep=True)

        def put_states(t: float) -> None:
            snapshot = DroneStates(stamp_s=t, frame_id=int(t * 120), states=[
                DroneState(drone=r.name, stamp_s=t, frame_id=int(t * 120), position=[*r.initial_position[:2], 1.0],
                           velocity=[0, 0, 0], covariance=np.eye(6) * 1e-4, lost=False) for r in mission.drones])
            session.put(keys.STATES, snapshot.encode(), **qos(keys.STATES, **lockstep).kwargs())

        put_states(0.5)
        # no token before a phase runs: the drones are still taking off
        assert not alive.wait_for(lambda up: up, 1.0)
        # published while the sequencer stepped tick 4: the workers plan on it from tick 5 on
        session.put(keys.MISSION_PATTERN, pattern_update(mission, 0, {"default": 6}, 0.4, 0.4).encode(),
                    **qos(keys.MISSION_PATTERN, **lockstep).kwargs())
        assert alive.wait_for(lambda up: up == {keys.alive("cf1"), keys.alive("cf2")}, 10.0)

        session.put(keys.SIM_CLOCK, ClockTick(tick=5, t_s=0.5, dt_s=0.1).encode(), **qos(keys.SIM_CLOCK, **lockstep).kwargs())
        with arrived:
            assert arrived.wait_for(lambda: len(setpoints) == 2 and len(plans) == 2, 30.0)
        assert {s.drone for s in setpoints} == {"cf1", "cf2"} and {s.tick for s in setpoints} == {5}
        assert all(s.frame_id == 60 for s in setpoints) and {p.group for p in plans} == {"default"}

        assert ask(_request("revoke", ["cf1"], 3)).drones == ("cf2",)
        assert alive.wait_for(lambda up: up == {keys.alive("cf2")}, 10.0)
        # land: cf2 keeps its planner (and token) and descends
        assert not ask(_request("land", ["cf1"], 4)).ok  # not planned here any more
        assert ask(_request("land", ["cf2"], 4)).ok
        put_states(0.6)
        session.put(keys.SIM_CLOCK, ClockTick(tick=6, t_s=0.6, dt_s=0.1).encode(), **qos(keys.SIM_CLOCK, **lockstep).kwargs())
        with arrived:
            assert arrived.wait_for(lambda: any(s.tick == 6 for s in setpoints) and rates, 30.0)
        (landing,) = [s for s in setpoints if s.tick == 6]
        assert landing.drone == "cf2" and landing.position[2] < 1.0 and landing.velocity[2] < 0
        # its rate, once it has two cycles to measure it on
        assert [(r.worker, r.drones, r.cycle) for r in rates] == [("wt", ("cf2",), 2)] and rates[0].planner_hz > 0
        process.send_signal(signal.SIGTERM)
        output = process.communicate(timeout=30)[0].decode()
        assert process.returncode == 0 and "Traceback" not in output
        assert workers.wait_for(lambda up: not up, 10.0) and alive.wait_for(lambda up: not up, 10.0)
    finally:
        if process.poll() is None:
            os.kill(process.pid, signal.SIGKILL)
            process.wait()
        for sub in subs:
            sub.undeclare()


def _stationary_plan(drone: str, worker: str, tick: int, xy, horizon: int) -> Plan:
    trajectory = np.tile([*xy, 1.0], (horizon + 1, 1))
    return Plan(drone=drone, group="default", worker=worker, cycle=tick, tick=tick, stamp_s=0.1 * tick, dt_s=0.1,
                trajectory=trajectory, covariance=np.tile(np.eye(3) * 1e-4, (horizon + 1, 1, 1)), planner_hz=10.0)


def _setpoint_of_tick(session, endpoint: str, tick: int, before: list[Plan], after: list[Plan], *,
                      tokens_of=("cf2", "cf3"), sequencer_swarm: tuple[str, ...] | None = None,
                      mission_file: str = MISSION) -> Setpoint:
    """cf1's setpoint of lockstep `tick` from a fresh worker `wt` hosting it, in the mission's first phase: the plans
    in `before` are published before the tick, those in `after` right after it; the test holds the swarm/alive
    tokens of `tokens_of`. With `sequencer_swarm`, a sequencer lives and acknowledges the tick listing those drones
    as the swarm."""
    mission = load_mission(mission_file)
    lockstep = dict(lockstep=True)
    alive = LivelinessWatcher(session, keys.ALL_ALIVE)
    workers = LivelinessWatcher(session, keys.ALL_WORKERS)
    got: list[Setpoint] = []
    arrived = threading.Condition()

    def on_setpoint(_key, setpoint):
        with arrived:
            got.append(setpoint)
            arrived.notify_all()

    sub = subscribe(session, keys.setpoint("cf1"), Setpoint, on_setpoint)
    # the drones planned elsewhere: the test holds their tokens
    tokens = [session.liveliness().declare_token(keys.alive(d)) for d in tokens_of]
    if sequencer_swarm is not None:
        tokens.append(session.liveliness().declare_token(keys.process_alive("sequencer")))
    process = subprocess.Popen([sys.executable, "-m", "groundstation.cli.main", "worker", "--mission", mission_file,
                                "--worker-id", "wt", "--drone", "cf1", "--samples", "64", "--horizon", "5",
                                "--connect", endpoint], stdout=subprocess.PIPE, stderr=subprocess.STDOUT)
    try:
        t = 0.1 * tick
        snapshot = DroneStates(stamp_s=t, frame_id=int(round(t * 120)), states=[
            DroneState(drone=r.name, stamp_s=t, frame_id=int(round(t * 120)),
                       position=[*r.initial_position[:2], 1.0], velocity=[0, 0, 0], covariance=np.eye(6) * 1e-4,
                       lost=False) for r in mission.drones])
        assert alive.wait_for(lambda up: {keys.alive(d) for d in tokens_of} <= up, 10.0)
        assert workers.wait_for(lambda up: keys.worker("wt") in up, START_S), "the worker never came up"
        session.put(keys.STATES, snapshot.encode(), **qos(keys.STATES, **lockstep).kwargs())
        session.put(keys.MISSION_PATTERN, pattern_update(mission, 0, {"default": 6}, t - 0.1, t - 0.1).encode(),
                    **qos(keys.MISSION_PATTERN, **lockstep).kwargs())
        assert alive.wait_for(lambda up: keys.alive("cf1") in up, 30.0)
        for plan in before:
            session.put(keys.plan("default", plan.drone), plan.encode(), **qos(keys.ALL_PLANS, **lockstep).kwargs())
        session.put(keys.SIM_CLOCK, ClockTick(tick=tick, t_s=t, dt_s=0.1).encode(),
                    **qos(keys.SIM_CLOCK, **lockstep).kwargs())
        for plan in after:
            session.put(keys.plan("default", plan.drone), plan.encode(), **qos(keys.ALL_PLANS, **lockstep).kwargs())
        if sequencer_swarm is not None:
            session.put(keys.SEQUENCER_ACK, TickAck(tick=tick, source="sequencer", drones=sequencer_swarm).encode(),
                        **qos(keys.SEQUENCER_ACK, **lockstep).kwargs())
        with arrived:
            assert arrived.wait_for(lambda: got, 30.0), process.stdout.read1().decode(errors="replace")
        return got[0]
    finally:
        process.send_signal(signal.SIGTERM)
        try:
            process.communicate(timeout=30)
        except subprocess.TimeoutExpired:
            process.kill()
            process.wait()
        for token in tokens:
            token.undeclare()
        sub.undeclare()
        alive.undeclare()
        workers.undeclare()


def test_a_lockstep_cycle_plans_on_the_same_neighbour_plans_whichever_came_in_first(hub):
    """cf1's worker plans tick k in stage 1. cf2 (a stage-1 neighbour) counts with its plan of tick k-1, even when
    its plan of tick k is in first; cf3 (stage 0) with its plan of tick k, which the cycle waits for. Two fresh
    workers that hear those plans in opposite orders publish the same setpoint."""
    session, endpoint = hub
    tick = next(k for k in range(10, 100) if stage("wt", k) == 1)
    same = next(f"w{i}" for i in range(100) if stage(f"w{i}", tick) == 1)
    early = next(f"w{i}" for i in range(100) if stage(f"w{i}", tick) == 0)
    horizon = 5
    # all within the 0.7 m the collision term keeps from cf1 at (1.2, 0): the plan each cycle uses shows
    cf2 = [_stationary_plan("cf2", same, tick - 1, (1.7, 0.0), horizon),
           _stationary_plan("cf2", same, tick, (1.2, 0.5), horizon)]
    cf3 = [_stationary_plan("cf3", early, tick - 1, (0.7, 0.0), horizon),
           _stationary_plan("cf3", early, tick, (1.2, -0.5), horizon)]
    first = _setpoint_of_tick(session, endpoint, tick, before=[*cf2, cf3[0]], after=[cf3[1]])
    second = _setpoint_of_tick(session, endpoint, tick, before=[cf2[0], *cf3], after=[])
    assert first.tick == second.tick == tick
    assert np.array_equal(first.position, second.position) and np.array_equal(first.velocity, second.velocity)


def test_a_lockstep_cycle_plans_with_the_swarm_the_sequencer_lists_whatever_tokens_it_holds(hub):
    """A drone the sequencer revoked at tick k is out of cf1's swarm at k, though its dropped token has not reached
    cf1's worker yet: the cycle plans as if the token were gone. The same ack listing the drone puts it back."""
    session, endpoint = hub
    tick = next(k for k in range(10, 100) if stage("wt", k) == 1)
    same = next(f"w{i}" for i in range(100) if stage(f"w{i}", tick) == 1)  # its plan of tick k-1 is not waited on
    # cf2's shared plan holds it 0.45 m from cf1 at (1.2, 0), within the collision term's 0.7 m; it stands
    # elsewhere by its state, as a drone that left the swarm is seen
    cf2 = [_stationary_plan("cf2", same, tick - 1, (1.2, 0.45), 5)]
    revoked = _setpoint_of_tick(session, endpoint, tick, before=cf2, after=[], sequencer_swarm=("cf1", "cf3"))
    gone = _setpoint_of_tick(session, endpoint, tick, before=cf2, after=[], tokens_of=("cf3",),
                             sequencer_swarm=("cf1", "cf3"))
    listed = _setpoint_of_tick(session, endpoint, tick, before=cf2, after=[], sequencer_swarm=("cf1", "cf2", "cf3"))
    assert revoked.tick == gone.tick == listed.tick == tick
    assert np.array_equal(revoked.position, gone.position) and np.array_equal(revoked.velocity, gone.velocity)
    assert not np.array_equal(revoked.position, listed.position)


def test_a_worker_plans_each_phase_with_that_phase_s_gains(hub, tmp_path):
    """The same tick in the first phase: gains given to the second phase leave cf1's setpoint as the mission's own
    settings make it; the same gains given to the first phase change it."""
    session, endpoint = hub
    tick = next(k for k in range(10, 100) if stage("wt", k) == 0)  # no neighbour plan is waited on
    text = Path(MISSION).read_text()
    # the cycle's weights are all but one-hot (K 64, lambda 0.05): gains that pick another sample
    gains = "    planner: {attraction: {gain: 0.0}, control_effort: {weight: 50.0}}\n"
    variants = {}
    for phase in ("circle", "square"):
        marker = f"  - name: {phase}\n"
        assert marker in text
        path = tmp_path / f"gains_in_{phase}.yaml"
        path.write_text(text.replace(marker, marker + gains))
        variants[phase] = path
    plain = _setpoint_of_tick(session, endpoint, tick, before=[], after=[])
    later = _setpoint_of_tick(session, endpoint, tick, before=[], after=[], mission_file=str(variants["square"]))
    now = _setpoint_of_tick(session, endpoint, tick, before=[], after=[], mission_file=str(variants["circle"]))
    assert plain.tick == later.tick == now.tick == tick
    assert np.array_equal(plain.position, later.position) and np.array_equal(plain.velocity, later.velocity)
    assert not np.array_equal(plain.position, now.position)
