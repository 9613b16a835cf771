"""Seeded fuzzing of every reader of outside input: each mutated document is read or refused with the
reader's own error (PayloadError for bus payloads, MissionError for mission files), never anything else.
Session 30's fuzzing passes found RecursionError, OverflowError, TypeError and allocation failures here."""

from __future__ import annotations

import dataclasses
import json
import random

import pytest
import yaml

from fuzzing import mutations
from groundstation.bus import payloads as P
from groundstation.bus.payloads import PAYLOAD_TYPES, PayloadError
from groundstation.mission import MissionError, load_mission_text
from groundstation.runtime.formation import check_update
from test_bus_payloads import EXAMPLES

CASES_PER_PAYLOAD = 300
MISSION_CASES = 300


@pytest.mark.parametrize("payload_type", PAYLOAD_TYPES, ids=lambda t: t.__name__)
def test_a_mutated_payload_decodes_or_is_refused_with_a_payload_error(payload_type):
    document = json.loads(EXAMPLES[payload_type].encode())
    rng = random.Random(f"payload-{payload_type.__name__}")
    for what, mutated in mutations(document, rng, CASES_PER_PAYLOAD):
        try:
            payload_type.decode(json.dumps(mutated))
        except PayloadError:
            pass
        except Exception as exc:  # noqa: BLE001 - any other exception is the failure this test looks for
            pytest.fail(f"{payload_type.__name__}, {what}: {type(exc).__name__}: {exc}")


@pytest.mark.parametrize("path", ["mission_files/demo.yaml", "mission_files/gate.yaml", "mission_files/sysu.yaml"])
def test_a_mutated_mission_loads_or_is_refused_with_a_mission_error(path):
    document = yaml.safe_load(open(path, encoding="utf-8"))
    rng = random.Random(f"mission-{path}")
    refused = 0
    for what, mutated in mutations(document, rng, MISSION_CASES):
        try:
            mission = load_mission_text(yaml.safe_dump(mutated), source=f"{path} ({what})")
        except MissionError:
            refused += 1
            continue
        except Exception as exc:  # noqa: BLE001
            pytest.fail(f"{path}, {what}: {type(exc).__name__}: {exc}")
        assert mission.drones, what
    assert refused > MISSION_CASES // 3  # the mutations do reach the checks


def test_every_pattern_a_valid_mutated_mission_publishes_passes_the_workers_check():
    """What validation accepts, a worker must be able to plan on (runtime.formation.check_update)."""
    from groundstation.runtime.formation import pattern_update

    document = yaml.safe_load(open("mission_files/demo.yaml", encoding="utf-8"))
    rng = random.Random("mission-patterns")
    for what, mutated in mutations(document, rng, MISSION_CASES):
        try:
            mission = load_mission_text(yaml.safe_dump(mutated))
        except MissionError:
            continue
        agents = {g: len(mission.group_members(g)) for g in mission.group_names}
        for index in range(len(mission.phases)):
            check_update(pattern_update(mission, index, agents, start_s=0.0, stamp_s=0.0), mission.arena.box)


CONSUMER_CASES = 300


def test_a_setpoint_or_command_that_decodes_never_breaks_the_radio_manager():
    """A value within the payload's bounds packs into its CRTP packet (1e308 overflowed the float32)."""
    from groundstation.mission import load_mission
    from groundstation.radio import RadioManager, RadioManagerConfig

    mission = load_mission("mission_files/demo.yaml")
    for payload_type, deliver in ((P.Setpoint, lambda m, p: m.on_setpoint("cf1", p)),
                                  (P.RadioCommand, lambda m, p: m.on_command(p))):
        manager = RadioManager(mission, RadioManagerConfig(lockstep=False, require_takeoff=False, pose_hz=0.0))
        example = json.loads(_for_cf1(EXAMPLES[payload_type]).encode())
        delivered = 0
        for what, mutated in mutations(example, random.Random(f"radio-{payload_type.__name__}"), CONSUMER_CASES):
            try:
                payload = payload_type.decode(json.dumps(mutated))
            except PayloadError:
                continue
            try:
                deliver(manager, payload)
            except Exception as exc:  # noqa: BLE001
                pytest.fail(f"{payload_type.__name__}, {what}: {type(exc).__name__}: {exc}")
            delivered += 1
        assert delivered >= 20, payload_type  # enough of the mutations decode to reach the manager


def _for_cf1(payload):
    """The example addressed to cf1 of demo.yaml (the radio manager drops other drones' setpoints unread)."""
    return dataclasses.replace(payload, drone="cf1") if hasattr(payload, "drone") else payload


def test_a_plan_snapshot_or_track_that_decodes_never_breaks_a_planning_cycle():
    """What a worker reads from its neighbours and the tracker, through the planner to its setpoint."""
    import numpy as np
    import torch

    from groundstation.mission import load_mission
    from groundstation.planner import PlannerConfig
    from groundstation.runtime.formation import pattern_update
    from groundstation.runtime.worker_core import (BusView, HostedPlanner, Predictor, SwarmInfo, planning_problem,
                                                   setpoints)

    mission = load_mission("mission_files/crossing.yaml")
    info = SwarmInfo.of(mission)
    cfg = PlannerConfig.from_mapping({**mission.planner, "samples": 16, "horizon": 5})
    predictor = Predictor(cfg, torch.device("cpu"), torch.float32)
    pattern = pattern_update(mission, 0, {"red": 6, "blue": 6}, start_s=0.0, stamp_s=0.0)
    cov = np.eye(6) * 1e-4
    states = {r.name: P.DroneState(drone=r.name, stamp_s=0.2, frame_id=24, position=[*r.initial_position[:2], 1.0],
                                   velocity=[0, 0, 0], covariance=cov, lost=False) for r in mission.drones}
    steps = np.arange(cfg.horizon + 1)[:, None] * cfg.dt
    plan = P.Plan(drone="cf2", group="red", worker="w2", cycle=1, tick=None, stamp_s=0.1, dt_s=cfg.dt,
                  trajectory=np.c_[states["cf2"].position[:2] + steps * [0.3, 0.0], np.ones(len(steps))],
                  covariance=np.tile(np.eye(3) * 1e-4, (len(steps), 1, 1)), planner_hz=10.0)
    snapshot = P.DroneStates(stamp_s=0.2, frame_id=24, states=list(states.values()))
    tracks = P.ObstacleTracks(stamp_s=0.2, frame_id=24, tracks=[P.ObstacleTrack(
        id="box", position=[0.0, 0.0], velocity=[0.2, 0.0], covariance=np.eye(4) * 1e-3, radius=0.3)])
    hosted = HostedPlanner(cfg, "cpu")

    def view(**changes) -> BusView:
        parts = {"states": states, "plans": {"cf2": plan}, "tracks": {"red": tracks}, "pattern": pattern, **changes}
        return BusView(swarm=frozenset(states), **parts)

    readers = {P.Plan: lambda p: view(plans={"cf2": p}),
               P.DroneStates: lambda s: view(states={**states, **{x.drone: x for x in s.states}}),
               P.ObstacleTracks: lambda t: view(tracks={"red": t})}
    planned: dict[str, int] = {}
    for payload_type, make_view in readers.items():
        example = json.loads({P.Plan: plan, P.DroneStates: snapshot, P.ObstacleTracks: tracks}[payload_type].encode())
        for what, mutated in mutations(example, random.Random(f"planner-{payload_type.__name__}"), CONSUMER_CASES):
            try:
                payload = payload_type.decode(json.dumps(mutated))
            except PayloadError:
                continue
            bus = make_view(payload)
            if "cf1" not in bus.states:
                continue
            try:
                problem = planning_problem(["cf1"], bus, info, 0.2, predictor)
                for sp in setpoints(problem, hosted.plan(problem), predictor, cycle=1, tick=None, now_s=0.2,
                                    heights={"cf1": (1.0, 0.0)}):
                    sp.encode()
            except Exception as exc:  # noqa: BLE001
                pytest.fail(f"{payload_type.__name__}, {what}: {type(exc).__name__}: {exc}")
            planned[payload_type.__name__] = planned.get(payload_type.__name__, 0) + 1
    assert len(planned) == len(readers) and min(planned.values()) >= 20, planned


def test_a_mocap_frame_that_decodes_never_breaks_the_tracker_or_the_radio_manager():
    """Frames in sequence, each mutated once: a decoded one is fused and forwarded, whatever it carries."""
    from drivers.mocap_frame import MocapFrame, RigidBody
    from groundstation.mission import load_mission
    from groundstation.radio import RadioManager, RadioManagerConfig
    from groundstation.tracking import RoomCatalog
    from groundstation.tracking.tracker import Tracker

    mission = load_mission("mission_files/gate.yaml")
    tracker = Tracker(RoomCatalog.from_mission(mission))
    manager = RadioManager(mission, RadioManagerConfig(lockstep=False, require_takeoff=False, pose_hz=25.0))
    bodies = [RigidBody(r.name, tuple(r.initial_position), (0.0, 0.0, 0.0, 1.0)) for r in mission.drones]
    rng = random.Random("mocap")
    fused = 0
    for k in range(CONSUMER_CASES):
        frame = MocapFrame(k, k / 120, (*bodies, RigidBody("entry", (-2.0, 0.01 * k, 1.0), (0.0, 0.0, 0.0, 1.0))))
        what, mutated = next(mutations(json.loads(frame.encode()), rng, 1))
        try:
            decoded = MocapFrame.decode(json.dumps(mutated))
        except PayloadError:
            continue
        try:
            tracker.on_frame(decoded)
            manager.on_frame(decoded)
        except Exception as exc:  # noqa: BLE001
            pytest.fail(f"frame {k}, {what}: {type(exc).__name__}: {exc}")
        fused += 1
    assert fused >= 20
