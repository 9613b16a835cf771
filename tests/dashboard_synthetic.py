"""A short synthetic mission run, as the bus would carry it, for the dashboard's tests and figures.

No planner: each drone takes off from its initial position and glides to a point of the current
pattern (farthest-point samples of its inside lattice), publishing what the runtime publishes:
DroneState, Plan, Setpoint, PatternUpdate, PhaseUpdate, Event (phase_started, kill), ObstacleTracks,
RadioStats. Deterministic: same arguments, same payloads.

    python tests/dashboard_synthetic.py mission_files/aero.yaml --out /tmp/synthetic.rrd
    gs dashboard screenshot /tmp/synthetic.rrd --out docs/img/dashboard/synthetic_aero.png
"""

from __future__ import annotations

import argparse
import math
import threading
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from groundstation.bus import keys
from groundstation.bus.payloads import (DroneState, Event, GroupPattern, LinkStats, ObstacleTrack, ObstacleTracks,
                                        Payload, PatternUpdate, PhaseUpdate, Plan, RadioStats, Setpoint)
from groundstation.mission import load_mission
from groundstation.mission.schema import Mission
from groundstation.patterns import inside_lattice
from groundstation.runtime.formation import region_at, sized_description

# A small mission for the tests: 4 drones, two phases, a static obstacle (written to a file where a path is needed).
TEST_MISSION_YAML = """\
name: dashtest
arena: {size: [4.0, 4.0], ceiling: 2.0}
clock: {mode: lockstep, planner_hz: 10}
area_per_agent: 0.5
takeoff: {height: 1.0, duration_s: 1.0}
robots:
  cf1: {uri: radio://0/80/2M/E7E7E7E701, initial_position: [1.0, 0.0, 0.0]}
  cf2: {uri: radio://0/80/2M/E7E7E7E702, initial_position: [0.0, 1.0, 0.0]}
  cf3: {uri: radio://0/80/2M/E7E7E7E703, initial_position: [-1.0, 0.0, 0.0]}
  cf4: {uri: radio://0/80/2M/E7E7E7E704, initial_position: [0.0, -1.0, 0.0]}
obstacles:
  static: [{centre: [1.5, 1.5], radius: 0.2, name: pillar}]
phases:
  - {name: circle, pattern: circle, trigger: {type: timeout, after_s: 1.0}}
  - {name: square, pattern: square, trigger: {type: timeout, after_s: 1.0}}
"""

GAIN = 0.12          # fraction of the way to its target a drone covers per tick
CLIMB_S = 1.0        # takeoff duration
OBSTACLE_RADIUS = 0.25


@dataclass(frozen=True)
class SyntheticRun:
    """The payloads in publication order (key, payload), and the truth the tests compare against:
    states[k][drone] is the DroneState published at tick k; phase_starts the (t_s, phase name)."""

    messages: list[tuple[str, Payload]]
    states: list[dict[str, DroneState]]
    phase_starts: list[tuple[float, str]]
    killed: tuple[str, ...]


def _targets(group: GroupPattern, t_s: float, count: int) -> np.ndarray:
    """count farthest-point samples of the pattern's inside lattice, [count, 2] m."""
    cells = inside_lattice(region_at(group, t_s), 0.05).double().numpy()
    chosen = [int(np.argmin(np.linalg.norm(cells - cells.mean(0), axis=1)))]
    dist = np.linalg.norm(cells - cells[chosen[0]], axis=1)
    while len(chosen) < count:
        chosen.append(int(np.argmax(dist)))
        dist = np.minimum(dist, np.linalg.norm(cells - cells[chosen[-1]], axis=1))
    return cells[chosen]


def _assign(positions: np.ndarray, targets: np.ndarray) -> np.ndarray:
    """Greedy nearest assignment: target index per position."""
    d = np.linalg.norm(positions[:, None, :] - targets[None, :, :], axis=-1)
    out = np.full(len(positions), -1)
    for flat in np.argsort(d, axis=None, kind="stable"):
        i, j = divmod(int(flat), len(targets))
        if out[i] < 0 and j not in out:
            out[i] = j
    return out


def synthetic_run(mission: Mission, *, ticks: int = 60, phase_ticks: Sequence[int] = (0,), kill_tick: int | None = None,
                  kill: str | None = None, horizon: int = 10) -> SyntheticRun:
    """Payloads of `ticks` ticks of mission.clock.dt_s: phase i of the mission starts at tick phase_ticks[i];
    drone `kill` is killed (and lands) at kill_tick, and the pattern shrinks to the survivors."""
    dt = mission.clock.dt_s
    names = list(mission.drone_names)
    n = len(names)
    pos = np.array([r.initial_position for r in mission.drones], dtype=np.float64)
    vel = np.zeros_like(pos)
    height = mission.takeoff.height
    messages: list[tuple[str, Payload]] = []
    states: list[dict[str, DroneState]] = []
    phase_starts: list[tuple[float, str]] = []
    group: GroupPattern | None = None
    targets = pos[:, :2].copy()
    alive = np.ones(n, dtype=bool)
    frame = 0
    current = (0, mission.phases[0].name)
    for k in range(ticks):
        t = round(k * dt, 9)
        if k in phase_ticks:
            index = list(phase_ticks).index(k)
            phase = mission.phases[index]
            current = (index, phase.name)
            phase_starts.append((t, phase.name))
            messages.append((keys.MISSION_PHASE, PhaseUpdate(index=index, name=phase.name, phases=len(mission.phases),
                                                             started_s=t, trigger=phase.trigger.type)))
            messages.append((keys.EVENTS, Event(kind="phase_started", stamp_s=t, source="sequencer",
                                                message=f"phase {phase.name} started", data={"index": index})))
            living = int(alive.sum())
            group = GroupPattern(desc=sized_description(phase.pattern, n, mission.area_per_agent), centre=list(phase.centre or (0.0, 0.0)),
                                 scale=math.sqrt(living / n), agents=living, reference_agents=n, path=[], speed=0.0,
                                 start_s=t)
            messages.append((keys.MISSION_PATTERN, PatternUpdate(phase_index=index, phase_name=phase.name, stamp_s=t,
                                                                 groups={keys.DEFAULT_GROUP: group})))
            targets = _retarget(group, t, pos, alive)
        if kill is not None and k == kill_tick:
            i = names.index(kill)
            alive[i] = False
            messages.append((keys.EVENTS, Event(kind="kill", stamp_s=t, source="sequencer", drone=kill,
                                                message=f"{kill} killed by the operator; it lands")))
            assert group is not None, "kill_tick must come after the first phase"
            living = int(alive.sum())
            group = GroupPattern(desc=group.desc, centre=group.centre, scale=math.sqrt(living / n), agents=living,
                                 reference_agents=n, path=[], speed=0.0, start_s=group.start_s)
            messages.append((keys.MISSION_PATTERN, PatternUpdate(phase_index=current[0], phase_name=current[1],
                                                                 stamp_s=t, groups={keys.DEFAULT_GROUP: group})))
            targets = _retarget(group, t, pos, alive)
        # move: glide in xy towards the target, climb to the takeoff height (killed drones descend)
        goal_z = np.where(alive, height, 0.0)
        climb = np.clip(dt / CLIMB_S * height, 0, None)
        new = pos.copy()
        new[:, :2] += np.where(alive[:, None] & (pos[:, 2:] > 0.5 * height), GAIN * (targets - pos[:, :2]), 0.0)
        new[:, 2] = np.where(goal_z > pos[:, 2], np.minimum(goal_z, pos[:, 2] + climb), np.maximum(goal_z, pos[:, 2] - climb))
        vel, pos = (new - pos) / dt, new
        frame += 12
        tick_states = {}
        for i, name in enumerate(names):
            state = DroneState(drone=name, stamp_s=t, frame_id=frame, position=pos[i], velocity=vel[i],
                               covariance=np.eye(6) * 1e-4, lost=False)
            tick_states[name] = state
            messages.append((keys.state(name), state))
        states.append(tick_states)
        tracks = ObstacleTracks(stamp_s=t, frame_id=frame, tracks=(ObstacleTrack(
            id="ball", position=[2.4 * math.cos(0.4 * t), -2.4], velocity=[-0.96 * math.sin(0.4 * t), 0.0],
            covariance=np.diag([0.01, 0.01, 0.05, 0.05]), radius=OBSTACLE_RADIUS),))
        messages.append((keys.OBSTACLE_TRACKS, tracks))
        for i, name in enumerate(names):
            traj = [pos[i].copy()]
            for _ in range(horizon):
                p = traj[-1].copy()
                if alive[i]:
                    p[:2] += GAIN * (targets[i] - p[:2])
                traj.append(p)
            messages.append((keys.plan(keys.DEFAULT_GROUP, name), Plan(
                drone=name, group=keys.DEFAULT_GROUP, worker=f"w{i + 1}", cycle=k, tick=k, stamp_s=t, dt_s=dt,
                trajectory=np.array(traj),
                covariance=np.tile(np.eye(3) * 1e-3, (horizon + 1, 1, 1)), planner_hz=1 / dt - 0.05 * (i % 5))))
            messages.append((keys.setpoint(name), Setpoint(
                drone=name, cycle=k, tick=k, stamp_s=t + 0.004 + 0.001 * (i % 3), frame_id=frame, frame_stamp_s=t,
                position=traj[1], velocity=vel[i], acceleration=[0, 0, 0], yaw=0.0)))
        if k % 10 == 0:
            messages.append((keys.RADIO_STATS, RadioStats(radio="radio://0/80/2M", stamp_s=t, window_s=1.0,
                                                          packets_per_s=100.0 * n, budget_used=0.1 * n / 10,
                                                          links=tuple(LinkStats(drone=name, uri="radio://0/80/2M/E7E7E7E701",
                                                                                sent=100, acked=99 - i % 3, ack_rate=(99 - i % 3) / 100,
                                                                                latency_ms_mean=2.0 + 0.1 * i, latency_ms_max=4.0)
                                                                      for i, name in enumerate(names)))))
    return SyntheticRun(messages, states, phase_starts, (kill,) if kill else ())


def _retarget(group: GroupPattern, t: float, pos: np.ndarray, alive: np.ndarray) -> np.ndarray:
    targets = pos[:, :2].copy()
    living = np.flatnonzero(alive)
    points = _targets(group, t, len(living))
    targets[living] = points[_assign(pos[living, :2], points)]
    return targets


def publish(session, messages: Sequence[tuple[str, Payload]]) -> None:
    """Publish every message on its key (BLOCK congestion control: nothing is dropped on the way)."""
    from zenoh import CongestionControl

    publishers = {}
    for key, payload in messages:
        pub = publishers.get(key)
        if pub is None:
            pub = publishers[key] = session.declare_publisher(key, congestion_control=CongestionControl.BLOCK)
        pub.put(payload.encode())
    for pub in publishers.values():
        pub.undeclare()


def wait_until_matched(session, keys_: Sequence[str], timeout: float = 10.0) -> None:
    """Block until a subscriber matches each key (the dashboard has subscribed); TimeoutError otherwise."""
    for key in keys_:
        matched = threading.Event()
        pub = session.declare_publisher(key)
        listener = pub.declare_matching_listener(lambda status: status.matching and matched.set())
        if getattr(pub.matching_status, "matching", pub.matching_status) is True:
            matched.set()
        ok = matched.wait(timeout)
        listener.undeclare()
        pub.undeclare()
        if not ok:
            raise TimeoutError(f"no subscriber matched {key} within {timeout} s")


def main() -> None:
    from groundstation.bus.session import close_quietly, free_tcp_port, open_session
    from groundstation.dashboard import BusOptions, Dashboard

    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("mission", type=Path)
    parser.add_argument("--out", type=Path, required=True, help=".rrd to write")
    parser.add_argument("--ticks", type=int, default=90)
    args = parser.parse_args()
    mission = load_mission(args.mission)
    phase_ticks = [0, args.ticks // 2] if len(mission.phases) > 1 else [0]
    run = synthetic_run(mission, ticks=args.ticks, phase_ticks=phase_ticks, kill_tick=args.ticks // 3,
                        kill=mission.drone_names[len(mission.drone_names) // 2])
    port = free_tcp_port()
    hub = open_session(listen=[f"tcp/127.0.0.1:{port}"])
    try:
        with Dashboard(BusOptions(connect=(f"tcp/127.0.0.1:{port}",)), mission=mission, record=args.out) as dash:
            wait_until_matched(hub, [keys.state(mission.drone_names[0]), keys.MISSION_PHASE, keys.EVENTS])
            publish(hub, run.messages)
            expected = sum(1 for key, _ in run.messages if key.endswith("/state"))
            dash.recorder.wait_for(lambda logged: logged.get("state", 0) >= expected, timeout=60)
    finally:
        close_quietly(hub)
    print(f"wrote {args.out}")


if __name__ == "__main__":
    main()
