"""The hardware-side chain end to end: real `gs sim`, `gs radio` and `gs tracker` processes on a zenoh hub.

The test is the rest of the system: it opens the hub, holds the swarm/alive tokens and the sequencer's token,
and answers every lockstep tick like a planner (a setpoint per drone to a fixed target) and a sequencer (the
tick's ack, the takeoff command). What it checks: takeoff through radio/cmd, drones flying to their targets,
tracker states and sim/truth agreeing, exactly one tick per complete answer, a drone whose token is dropped no
longer waited for and landed by its virtual Crazyflie's watchdog, malformed payloads dropped and counted,
clean exits on SIGTERM. A second test flies a takeoff in realtime.
"""

from __future__ import annotations

import signal
import subprocess
import sys
import threading
import time
from pathlib import Path

import numpy as np
import pytest

from drivers.mock_radio import AirBurst, AirPacket
from groundstation.bus import keys
from groundstation.bus.payloads import (ClockTick, DroneState, Event, RadioCommand, RadioStats, Setpoint, SimTruth,
                                        TickAck)
from groundstation.bus.session import close_quietly, free_tcp_port, open_session
from groundstation.bus.subscriber import subscribe
from groundstation.mission import load_mission

pytestmark = [pytest.mark.e2e, pytest.mark.timeout(300)]

GS = Path(sys.executable).with_name("gs")
DEMO = "mission_files/demo.yaml"
START_S = 150.0  # three interpreters (each importing torch for the mission checks) start on a shared 2-core machine
WAIT_S = 30.0
ABSENCE_S = 0.4  # how long "no next tick" is watched for


class Hub:
    """The test's session: what it has seen on the bus, and waits on it."""

    def __init__(self) -> None:
        self.port = free_tcp_port()
        self.session = open_session(listen=[f"tcp/127.0.0.1:{self.port}"])
        self.cv = threading.Condition()
        self.ticks: dict[int, ClockTick] = {}
        self.states: dict[str, DroneState] = {}
        self.truth: dict[int, SimTruth] = {}
        self.events: list[Event] = []
        self.stats: list[RadioStats] = []
        self.subs = [subscribe(self.session, keys.SIM_CLOCK, ClockTick, lambda k, t: self._put(self.ticks, t.tick, t)),
                     subscribe(self.session, keys.ALL_STATES, DroneState, lambda k, s: self._put(self.states, s.drone, s)),
                     subscribe(self.session, keys.SIM_TRUTH, SimTruth, lambda k, t: self._put(self.truth, t.tick, t)),
                     subscribe(self.session, keys.EVENTS, Event, lambda k, e: self._append(self.events, e)),
                     subscribe(self.session, keys.RADIO_STATS, RadioStats, lambda k, s: self._append(self.stats, s))]

    def _put(self, table, key, value) -> None:
        with self.cv:
            table[key] = value
            self.cv.notify_all()

    def _append(self, table, value) -> None:
        with self.cv:
            table.append(value)
            self.cv.notify_all()

    def wait(self, predicate, timeout: float = WAIT_S) -> bool:
        with self.cv:
            return self.cv.wait_for(predicate, timeout)

    def put(self, key: str, payload) -> None:
        self.session.put(key, payload if isinstance(payload, bytes) else payload.encode())

    def close(self) -> None:
        close_quietly(self.session)


def _start(hub: Hub, tmp_path: Path, *extra: str, sim: tuple[str, ...] = ()) -> dict[str, subprocess.Popen]:
    endpoint = f"tcp/127.0.0.1:{hub.port}"
    procs = {}
    for name, args in (("radio", ()), ("tracker", ()), ("sim", ("--tick-timeout", "20", *sim))):
        err = open(tmp_path / f"{name}.err", "w")
        procs[name] = subprocess.Popen([str(GS), name, DEMO, "--connect", endpoint, *args, *extra],
                                       stdout=subprocess.DEVNULL, stderr=err)
    return procs


def _stop(procs: dict[str, subprocess.Popen], tmp_path: Path) -> dict[str, str]:
    for p in procs.values():
        if p.poll() is None:
            p.send_signal(signal.SIGTERM)
    codes = {name: p.wait(timeout=20) for name, p in procs.items()}
    logs = {name: (tmp_path / f"{name}.err").read_text() for name in procs}
    for name, log in logs.items():
        assert "Traceback" not in log, f"{name}:\n{log}"
    assert codes == dict.fromkeys(procs, 0), logs
    return logs


@pytest.fixture
def hub():
    h = Hub()
    yield h
    h.close()


def test_lockstep_chain_flies_lands_a_dropped_drone_and_survives_bad_payloads(hub, tmp_path):
    mission = load_mission(DEMO)
    names = list(mission.drone_names)
    targets = {r.name: np.array([1.3 * r.initial_position[0], 1.3 * r.initial_position[1], 1.0]) for r in mission.drones}
    tokens = {d: hub.session.liveliness().declare_token(keys.alive(d)) for d in names}
    sequencer = hub.session.liveliness().declare_token(keys.process_alive("sequencer"))
    procs = _start(hub, tmp_path)
    try:
        flying = list(names)

        def target(d: str, k: int) -> np.ndarray:
            # ticks 50-69: cf1 sent 1 m past the arena's +x wall (x 2 m), which the radio's geofence holds it at
            return np.array([3.0, *targets[d][1:]]) if d == "cf1" and 50 <= k < 70 else targets[d]

        def answer(k: int, drones, *, ack: bool = True) -> None:
            for d in drones:
                s = hub.states[d]
                hub.put(keys.setpoint(d), Setpoint(drone=d, cycle=k, tick=k, stamp_s=hub.ticks[k].t_s,
                                                   frame_id=s.frame_id, frame_stamp_s=s.stamp_s, position=target(d, k),
                                                   velocity=[0, 0, 0], acceleration=[0, 0, 0], yaw=0.0))
            if ack:
                hub.put(keys.SEQUENCER_ACK, TickAck(tick=k, source="sequencer", drones=(), commands=int(k == 0)))

        for k in range(96):
            assert hub.wait(lambda: k in hub.ticks, START_S if k == 0 else WAIT_S), f"no tick {k}"
            t_k = hub.ticks[k].t_s
            assert t_k == pytest.approx(0.1 * k) and (k == 0 or k - 1 in hub.ticks)
            assert hub.wait(lambda: all(d in hub.states and hub.states[d].stamp_s >= t_k - 1e-9 for d in flying)), \
                f"tick {k}: states stamped t_k did not come"
            if k == 0:  # the sequencer's takeoff, tagged with the tick: the sim waits until it is on air
                hub.put(keys.RADIO_CMD, RadioCommand(action="takeoff", drones=(), stamp_s=0.0, tick=0))
            if k == 30:  # one drone's answer missing: the sim must not move on
                answer(k, [d for d in flying if d != "cf2"])
                assert not hub.wait(lambda: k + 1 in hub.ticks, ABSENCE_S)
                answer(k, ["cf2"], ack=False)
            elif k == 31:  # every drone answered, the sequencer did not: no tick either
                answer(k, flying, ack=False)
                assert not hub.wait(lambda: k + 1 in hub.ticks, ABSENCE_S)
                hub.put(keys.SEQUENCER_ACK, TickAck(tick=k, source="sequencer", drones=()))
            else:
                if k == 32:  # malformed input on the air and on a setpoint key, an impostor setpoint
                    hub.put(keys.air(80), b"\x07garbage")
                    hub.put(keys.air(90), AirBurst((AirPacket(80, "2M", 0xE7E7E7E701, 0.0, b"\x7c\x00"),)).encode())
                    hub.put(keys.setpoint("cf1"), b'{"v": 1, "drone": "cf1"}')
                    hub.put(keys.setpoint("cf1"), b"\xff\xfe not json")
                    hub.put(keys.setpoint("cf1"), Setpoint(drone="cf2", cycle=0, tick=k, stamp_s=0, frame_id=0,
                                                           frame_stamp_s=0, position=[9, 9, 9], velocity=[0, 0, 0],
                                                           acceleration=[0, 0, 0], yaw=0.0))
                answer(k, flying)
            if k == 45:  # everyone hovers at its target: in the tracker's states and in the sim's truth
                for d in names:
                    assert hub.states[d].position == pytest.approx(targets[d], abs=0.03), d
                    assert not hub.states[d].lost
                    assert hub.wait(lambda: k in hub.truth)
                    assert hub.truth[k].positions[d] == pytest.approx(targets[d], abs=0.03), d
                tokens.pop("cf6").undeclare()  # its worker is gone: no more setpoints, no more waiting for it
                flying.remove("cf6")
            if k == 69:
                assert hub.wait(lambda: k in hub.truth)
                assert hub.truth[k].positions["cf1"] == pytest.approx([2.0, *targets["cf1"][1:]], abs=0.03)
        assert hub.wait(lambda: 95 in hub.truth)
        final = hub.truth[95]
        assert final.crashed == ()
        assert final.positions["cf6"][2] == pytest.approx(0.0, abs=0.01)  # landed by its commander watchdog
        assert final.positions["cf6"][:2] == pytest.approx(targets["cf6"][:2], abs=0.05)
        for d in flying:
            assert final.positions[d] == pytest.approx(targets[d], abs=0.03)
        assert hub.wait(lambda: any(e.kind == "watchdog" and e.drone == "cf6" for e in hub.events))
        watchdog = next(e for e in hub.events if e.kind == "watchdog")
        assert watchdog.stamp_s == pytest.approx(4.5 + 0.5, abs=0.11)  # last setpoint at tick 45 (t = 4.5 s)
        assert hub.wait(lambda: hub.stats and hub.stats[-1].stamp_s > 9.0)
        stats = hub.stats[-1]
        assert stats.dropped_payloads == 3  # two malformed setpoint payloads, one impostor
        # frame at t_k -> on the drone: 3 pose packets then 6 setpoints queue on one dongle (1 ms each), + 2 ms latency
        assert 4.0 < stats.run_frame_latency_ms_p50 < stats.run_frame_latency_ms_p95 < 12.0
        cf1 = next(link for link in stats.links if link.drone == "cf1")
        assert cf1.setpoints == 5 and cf1.ack_rate == 1.0  # 0.5 s of 10 Hz setpoints, lossless air
        assert not any(e.kind == "crash" for e in hub.events)
        fenced = [e for e in hub.events if e.kind == "geofence"]
        assert [(e.source, e.drone, e.stamp_s) for e in fenced] == [("radio", "cf1", pytest.approx(5.0))]
        assert fenced[0].data["outside_m"] == pytest.approx(3.0 - 2.0)
    finally:
        logs = _stop(procs, tmp_path)
    assert "dropping malformed AirBurst on sim/air/80" in logs["sim"]
    assert "'wrong_channel': 1" in logs["sim"] and "0 tick timeouts" in logs["sim"]
    assert "'late': 0" in logs["sim"]  # every air packet was in before the physics it belongs to
    assert "dropping malformed Setpoint on swarm/cf1/setpoint" in logs["radio"]
    sequencer.undeclare()


def test_realtime_chain_takes_off(hub, tmp_path):
    procs = _start(hub, tmp_path, "--realtime", sim=("--wait-for", "radio,tracker"))  # no sequencer here
    try:
        assert hub.wait(lambda: len(hub.ticks) >= 2, START_S), "the realtime sim publishes no ticks"
        names = list(load_mission(DEMO).drone_names)
        assert hub.wait(lambda: len(hub.states) == len(names))
        start = time.monotonic()
        hub.put(keys.RADIO_CMD, RadioCommand(action="takeoff", drones=(), stamp_s=0.0, height=0.5, duration_s=1.0))
        assert hub.wait(lambda: all(hub.states[d].position[2] > 0.45 for d in names), 15.0)
        assert time.monotonic() - start > 0.5  # it took real time: the takeoff lasts 1 s of sim time
        ticks = sorted(hub.ticks.values(), key=lambda t: t.tick)
        assert all(b.t_s - a.t_s == pytest.approx(0.1, abs=1e-6) for a, b in zip(ticks, ticks[1:]) if b.tick == a.tick + 1)
    finally:
        _stop(procs, tmp_path)


def test_a_tick_nobody_answers_goes_on_after_its_timeout_and_the_sim_says_so(hub, tmp_path):
    """The sequencer (here the test) answers ticks 0 and 2 but not 1: the sim waits --tick-timeout, then steps on
    and publishes a tick_timeout event naming who was missing (the run summary counts them)."""
    sequencer = hub.session.liveliness().declare_token(keys.process_alive("sequencer"))
    err = open(tmp_path / "sim.err", "w")
    procs = {"sim": subprocess.Popen([str(GS), "sim", DEMO, "--connect", f"tcp/127.0.0.1:{hub.port}", "--wait-for",
                                      "sequencer", "--tick-timeout", "2"], stdout=subprocess.DEVNULL, stderr=err)}
    try:
        for k in (0, 1, 2, 3):
            assert hub.wait(lambda: k in hub.ticks, START_S if k == 0 else WAIT_S), f"no tick {k}"
            if k != 1:
                hub.put(keys.SEQUENCER_ACK, TickAck(tick=k, source="sequencer", drones=()))
        assert hub.wait(lambda: any(e.kind == "tick_timeout" for e in hub.events)), "no tick_timeout event"
        with hub.cv:
            timeouts = [e for e in hub.events if e.kind == "tick_timeout"]
    finally:
        logs = _stop(procs, tmp_path)
        sequencer.undeclare()
    assert len(timeouts) == 1, timeouts
    (event,) = timeouts
    assert event.source == "sim" and event.stamp_s == pytest.approx(0.1)
    assert event.data == {"tick": 1, "waited_s": 2.0, "drones": [], "sequencer": True, "commands": 0, "radio": False}
    assert event.message == "tick 1 (t=0.10 s): no answer after 2.0 s from the sequencer's ack; going on"
    assert event.message in logs["sim"]


def test_a_realtime_tracker_whose_mocap_stream_stops_marks_every_drone_lost(hub, tmp_path):
    """A bridge that dies sends nothing more: the tracker marks every drone lost after SILENCE_S of wall time
    (frames alone would never tell it), and a frame brings them back."""
    from drivers.mocap_frame import MocapFrame, RigidBody
    from groundstation.processes.tracker import SILENCE_S

    mission = load_mission(DEMO)
    names = list(mission.drone_names)

    def frame(k: int) -> MocapFrame:
        return MocapFrame(k, k / 120.0, tuple(RigidBody(d, mission.robots[d].initial_position, (0.0, 0.0, 0.0, 1.0))
                                              for d in names))

    err = open(tmp_path / "tracker.err", "w")
    procs = {"tracker": subprocess.Popen([str(GS), "tracker", DEMO, "--connect", f"tcp/127.0.0.1:{hub.port}",
                                          "--realtime"], stdout=subprocess.DEVNULL, stderr=err)}
    try:
        k = 0
        deadline = time.monotonic() + START_S
        while not hub.wait(lambda: len(hub.states) == len(names), 0.2):  # until the tracker has subscribed
            assert time.monotonic() < deadline, "the tracker published no state"
            hub.put(keys.MOCAP_FRAME, frame(k))
            k += 1
        silent_from = time.monotonic()
        assert hub.wait(lambda: {e.drone for e in hub.events if e.kind == "tracking_lost"} == set(names))
        assert time.monotonic() - silent_from >= SILENCE_S - 0.2  # not before the stream had been silent that long
        assert hub.wait(lambda: all(hub.states[d].lost for d in names))
        hub.put(keys.MOCAP_FRAME, frame(k + 240))
        assert hub.wait(lambda: {e.drone for e in hub.events if e.kind == "tracking_regained"} == set(names))
    finally:
        logs = _stop(procs, tmp_path)
    assert "no motion-capture frame fused for" in logs["tracker"]
