"""A planner worker's pure part: what it heard on the bus -> GRF-MPPI inputs -> Plan and Setpoint payloads.

A worker hosting n drones plans them in one call as B = n problems of one agent each (so drones of
different groups, each with its own pattern, share a batch). For hosted drone i (problem i):

- its state [x, y, vx, vy] from its DroneState (the tracker's motion-capture estimate);
- its group's region at the planning time (groundstation.runtime.formation.region_at);
- occupants: the positions of its group's drones in the swarm (eq:attraction's unoccupied grid);
- neighbours: the group's other drones in the swarm within the sensing radius (the max_neighbours
  whose predicted paths come closest to the drone's own over the horizon, as in the batch simulator),
  each as its last shared plan rolled forward by one UKF step per cycle of age (eq:ukf_neighbor,
  groundstation.prediction.roll_forward_shared_trajectory); a group that does not
  share plans, or a neighbour whose plan is missing or stale, is predicted from its motion-capture
  state with the constant-velocity UKF instead;
- obstacles: the tracker's tracks for the drone's group (obstacles/<group>/tracks: every obstacle and
  every airborne drone of the other groups) and the group's own drones that have left the swarm
  (landing, landed, hovering after their worker was killed) within reach of the drone's height, all
  predicted over the horizon with the constant-velocity model (eq:ukf_obstacle). Other groups' plans
  are never read.

Shapes: B hosted drones, H the horizon, J neighbours and O obstacles per drone (padded, `valid`).
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field

import numpy as np
import torch
from torch import Tensor

from groundstation.bus.payloads import DroneState, GroupPattern, ObstacleTracks, Plan, PatternUpdate, Setpoint
from groundstation.mission import Mission
from groundstation.planner import (Entities, GrfMppi, PlannerConfig, PlanningContext, hold_plans, pattern_batch,
                                   select_neighbours)
from groundstation.planner import Plan as PlannerPlan
from groundstation.prediction import NeighbourPredictionConfig, TrackerConfig, roll_forward_shared_trajectory
from groundstation.prediction.constant_velocity import cv_process_noise, cv_transition
from groundstation.patterns import Pattern
from groundstation.patterns.moving import horizon_shift
from groundstation.runtime.formation import centre_at, region_at

PADDING_POSITION = 1.0e4  # m: where padding entities sit (masked by `valid` anyway; far, so no term sees them)
PADDING_VARIANCE = 1.0e-4  # m^2: a positive-definite covariance for padding entities (Cholesky-safe)
STATE_COVARIANCE_FLOOR = 1.0e-6  # m^2 / (m/s)^2 added to tracked covariances (Cholesky-safe)
CLIMB_SPEED_M_S = 0.4  # how fast a worker moves its setpoints' z to a new height (the Crazyflie's landing speed)


@dataclass(frozen=True)
class SwarmInfo:
    """What a worker knows of the mission's drones: their groups, whether groups share plans, body radii, height."""

    group_of: Mapping[str, str]
    share_plans: Mapping[str, bool]
    radius: Mapping[str, float]
    flight_height: float

    @staticmethod
    def of(mission: Mission) -> SwarmInfo:
        return SwarmInfo(
            group_of={r.name: r.group for r in mission.drones},
            share_plans={g: mission.group(g).share_plans for g in mission.group_names},
            radius={r.name: mission.robot_type(r).radius for r in mission.drones},
            flight_height=mission.takeoff.height,
        )


@dataclass(frozen=True)
class BusView:
    """The latest of everything a worker subscribes to (a snapshot; the worker's process fills it).

    states: drone -> DroneState (every drone); plans: drone -> the last Plan received from its group
    (or made here); tracks: group -> the tracker's obstacles/<group>/tracks; swarm: drones whose swarm/alive token is
    up (planned by a living worker), the hosted ones included; pattern: the current mission/pattern (None
    before the first phase); landing: hosted drones told to land -> the disc each holds while it descends.
    """

    states: Mapping[str, DroneState]
    plans: Mapping[str, Plan]
    tracks: Mapping[str, ObstacleTracks]
    swarm: frozenset[str]
    pattern: PatternUpdate | None
    landing: Mapping[str, GroupPattern] = field(default_factory=dict)

    def target(self, drone: str, group: str) -> GroupPattern:
        """What the drone forms now: its landing disc, else its group's pattern."""
        return self.landing[drone] if drone in self.landing else self.pattern.groups[group]


@dataclass(frozen=True)
class PlanningProblem:
    """One batched planner call: state [B, 1, 4] (m, m/s) and the context; drones[b] is problem b."""

    drones: tuple[str, ...]
    state: Tensor
    context: PlanningContext
    frames: tuple[tuple[int, float], ...]  # (mocap frame id, its stamp s) each drone's state came from


_PLANAR = [0, 1, 3, 4]  # x, y, vx, vy of a DroneState's (x, y, z, vx, vy, vz)


def _planar_means(states: Sequence[DroneState]) -> np.ndarray:
    """[x, y, vx, vy] of DroneStates, [Q, 4]."""
    return np.array([(*s.position[:2], *s.velocity[:2]) for s in states], dtype=float).reshape(len(states), 4)


def _planar_states(states: Sequence[DroneState]) -> tuple[np.ndarray, np.ndarray]:
    """([x, y, vx, vy] [Q, 4], their covariances [Q, 4, 4]) of DroneStates (covariance of x, y, z, vx, vy, vz)."""
    cov = np.array([s.covariance for s in states], dtype=float).reshape(len(states), 6, 6)
    return _planar_means(states), cov[:, _PLANAR][:, :, _PLANAR] + np.eye(4) * STATE_COVARIANCE_FLOOR


class Predictor:
    """Horizon predictions of tracked entities and shared plans on the planner's device and dtype."""

    def __init__(self, cfg: PlannerConfig, device: torch.device, dtype: torch.dtype,
                 neighbour_config: NeighbourPredictionConfig | None = None) -> None:
        self.cfg, self.device, self.dtype = cfg, device, dtype
        self.tracker_config = TrackerConfig(dt=cfg.dt)
        self.neighbour_config = neighbour_config or NeighbourPredictionConfig()
        self._own_cov: Tensor | None = None
        self._horizon: tuple[Tensor, Tensor] | None = None

    @classmethod
    def for_mission(cls, cfg: PlannerConfig, mission: Mission, device: torch.device) -> Predictor:
        """A worker's predictor: the neighbour model of the mission's prediction section, as the batch benches
        read it, so that a mission plans alike in both."""
        return cls(cfg, device, cfg.torch_dtype, NeighbourPredictionConfig.from_mapping(mission.prediction.neighbours))

    def tracked(self, x: np.ndarray, cov: np.ndarray, elapsed_s: np.ndarray) -> tuple[Tensor, Tensor]:
        """Constant-velocity prediction (eq:ukf_obstacle) of Q tracks x [Q, 4], cov [Q, 4, 4] made
        elapsed_s [Q] seconds ago -> mean [Q, H+1, 2] m (step 0 = now), cov [Q, H+1, 2, 2] m^2.

        The constant-velocity model is linear, where the UKF's prediction is the Kalman prediction
        x' = F x, P' = F P F^T + Q exactly (filterpy 2.0, shared/API-NOTES.md); it is computed in that
        form because a worker predicts every drone and obstacle every cycle.
        """
        dd = dict(device=self.device, dtype=torch.float64)
        mean, p = torch.as_tensor(x, **dd), torch.as_tensor(cov, **dd)
        if len(x) and float(np.max(elapsed_s)) > 1e-6:
            age = torch.as_tensor(elapsed_s, **dd)
            f = torch.eye(4, **dd).expand(len(x), 4, 4).clone()
            f[:, 0, 2] = f[:, 1, 3] = age
            q = cv_process_noise(age, self.tracker_config.acceleration_std, **dd)
            mean, p = (f @ mean.unsqueeze(-1)).squeeze(-1), f @ p @ f.mT + q
        f_k, q_k = self._horizon_model()
        means = torch.einsum("kij,qj->qki", f_k, mean)
        covs = f_k @ p.unsqueeze(1) @ f_k.mT + q_k
        return means[..., :2].to(self.dtype), covs[..., :2, :2].to(self.dtype)

    def _horizon_model(self) -> tuple[Tensor, Tensor]:
        """(F^k, Q_k) for k = 0..H: the constant-velocity recursion x_k = F x_k-1, P_k = F P_k-1 F^T + Q
        unrolled, P_k = F^k P_0 F^kT + Q_k, with Q_k = F Q_k-1 F^T + Q the part that does not depend on the
        entity. Computed once; [H+1, 4, 4] each."""
        if self._horizon is None:
            dd = dict(device=self.device, dtype=torch.float64)
            f = cv_transition(self.cfg.dt, **dd)
            q = cv_process_noise(self.cfg.dt, self.tracker_config.acceleration_std, **dd)
            powers, noises = [torch.eye(4, **dd)], [torch.zeros(4, 4, **dd)]
            for _ in range(self.cfg.horizon):
                powers.append(f @ powers[-1])
                noises.append(f @ noises[-1] @ f.T + q)
            self._horizon = (torch.stack(powers), torch.stack(noises))
        return self._horizon

    def shared(self, plans: Sequence[Plan], now_s: float) -> tuple[Tensor, Tensor]:
        """Neighbours' shared plans rolled forward to now (eq:ukf_neighbor): one UKF step per cycle of age.
        -> mean [P, H+1, 2] m, cov [P, H+1, 2, 2] m^2."""
        dd = dict(device=self.device, dtype=torch.float64)
        mean = torch.as_tensor(np.stack([p.trajectory[:, :2] for p in plans]), **dd)
        cov = torch.as_tensor(np.stack([p.covariance[:, :2, :2] for p in plans]), **dd)
        cov = cov + torch.eye(2, **dd) * STATE_COVARIANCE_FLOOR
        age = torch.as_tensor([plan_age(p, now_s, self.cfg.dt) for p in plans], device=self.device)
        rolled_mean, rolled_cov = roll_forward_shared_trajectory(mean, cov, horizon_dt=self.cfg.dt, age=age,
                                                                 config=self.neighbour_config)
        return rolled_mean.to(self.dtype), rolled_cov.to(self.dtype)

    def own_covariance(self, plans: int) -> Tensor:
        """The covariance a worker shares with each of `plans` plans: from position_std it grows along the
        horizon by the neighbour model's UKF recursion (eq:ukf_neighbor). The model is linear, so the
        growth does not depend on the trajectory: computed once. -> [plans, H+1, 2, 2] m^2."""
        if self._own_cov is None:
            still = torch.zeros(1, self.cfg.horizon + 1, 2, dtype=torch.float64, device=self.device)
            _, self._own_cov = roll_forward_shared_trajectory(still, None, horizon_dt=self.cfg.dt, age=0,
                                                              config=self.neighbour_config)
        return self._own_cov.expand(plans, *self._own_cov.shape[1:])


def plan_age(plan: Plan, now_s: float, dt_s: float) -> int:
    """Planning cycles since `plan` was made (0 or more), counted in steps of dt_s."""
    return max(0, int(round((now_s - plan.stamp_s) / dt_s)))


def _usable(plan: Plan | None, now_s: float, cfg: PlannerConfig) -> bool:
    """A shared plan is used while it still covers the horizon of the same length and step."""
    return (plan is not None and plan.trajectory.shape[0] == cfg.horizon + 1 and abs(plan.dt_s - cfg.dt) < 1e-9
            and plan_age(plan, now_s, cfg.dt) < cfg.horizon)


def _pad(rows: Sequence[Sequence[tuple[Tensor, Tensor, float]]], horizon: int, device: torch.device,
         dtype: torch.dtype) -> Entities | None:
    """Per-problem lists of (mean [H+1, 2], cov [H+1, 2, 2], radius) -> Entities [B, 1, J, H+1, 2] padded."""
    j = max((len(r) for r in rows), default=0)
    if j == 0:
        return None
    b = len(rows)
    dd = dict(device=device, dtype=dtype)
    mean = torch.full((b, 1, j, horizon + 1, 2), PADDING_POSITION, **dd)
    cov = (torch.eye(2, **dd) * PADDING_VARIANCE).expand(b, 1, j, horizon + 1, 2, 2).clone()
    radius = torch.zeros(b, 1, j, **dd)
    valid = torch.zeros(b, 1, j, dtype=torch.bool, device=device)
    where = [(i, k) for i, entities in enumerate(rows) for k in range(len(entities))]
    if where:
        problem, slot = torch.tensor(where, device=device).unbind(1)
        flat = [entity for entities in rows for entity in entities]
        mean[problem, 0, slot] = torch.stack([m for m, _, _ in flat]).to(dtype)
        cov[problem, 0, slot] = torch.stack([c for _, c, _ in flat]).to(dtype)
        radius[problem, 0, slot] = torch.tensor([r for _, _, r in flat], **dd)
        valid[problem, 0, slot] = True
    return Entities(mean=mean, valid=valid, radius=radius, cov=cov)


@dataclass(frozen=True)
class _GroupView:
    """One group as its hosted drones see it this cycle: members (in the swarm or hosted here, with a state),
    their positions [M, 2], and the drones of the group that left the swarm."""

    name: str
    members: tuple[str, ...]
    positions: np.ndarray
    left: tuple[str, ...]

    @classmethod
    def of(cls, group: str, view: BusView, info: SwarmInfo, hosted: Sequence[str],
           mocap: Mapping[str, tuple[Tensor, Tensor]]) -> _GroupView:
        members = tuple(d for d in info.group_of if info.group_of[d] == group and d in view.states
                        and (d in view.swarm or d in hosted))
        positions = np.array([view.states[d].position[:2] for d in members], dtype=float).reshape(len(members), 2)
        left = tuple(d for d in view.states if info.group_of.get(d) == group and d not in members and d in mocap)
        return cls(group, members, positions, left)


def ranked_neighbours(members: Sequence[str], positions: np.ndarray,
                      predicted: Mapping[str, tuple[Tensor, Tensor] | None], cfg: PlannerConfig) -> dict[str, list[str]]:
    """The runtime's neighbour rule, for the members of one group at positions [M, 2] m now: each one's at most
    cfg.max_neighbours others within cfg.sensing_radius of it now, nearest first, by the batch simulator's ranking
    (planner.select_neighbours: the closest approach of the predicted mean paths, predicted[d][0] [H+1, 2] m, a
    member without one held where it is) with the positions now leading every path, so that no neighbour ranks
    farther than it is now (a shared plan rolled forward to now need not start at the drone's motion-capture
    position)."""
    now = torch.as_tensor(positions, dtype=torch.float64)
    paths = hold_plans(now, cfg.horizon)
    have = [k for k, d in enumerate(members) if predicted.get(d) is not None]
    if have:
        paths[have] = torch.stack([predicted[members[k]][0] for k in have]).to("cpu", torch.float64)
    leading = torch.cat((now[:, None], paths), dim=1)
    index, valid = select_neighbours(now[None], None, cfg.sensing_radius, cfg.max_neighbours, leading[None])
    return {d: [members[j] for j, seen in zip(row, ok) if seen]
            for d, row, ok in zip(members, index[0].tolist(), valid[0].tolist())}


def rolled_plans(plans: Mapping[str, Plan], now_s: float, predictor: Predictor) -> dict[str, tuple[Tensor, Tensor]]:
    """The shared plans still in use (_usable) rolled forward to now_s (eq:ukf_neighbor):
    {drone: (mean [H+1, 2] m, cov [H+1, 2, 2] m^2)}."""
    in_use = [d for d, p in plans.items() if _usable(p, now_s, predictor.cfg)]
    return dict(zip(in_use, zip(*predictor.shared([plans[d] for d in in_use], now_s)))) if in_use else {}


def planning_problem(drones: Sequence[str], view: BusView, info: SwarmInfo, now_s: float, predictor: Predictor,
                     *, sensed_s: float | None = None) -> PlanningProblem:
    """The batched GRF-MPPI call for the hosted `drones` (each must have a state and its group a pattern).

    now_s: now on the clock of the patterns and the shared plans (the sequencer's and the workers'); sensed_s:
    now on the clock that stamped the states and tracks (the sim's or the motion-capture system's), None when
    the two are one clock (lockstep). States and tracks are predicted over their age on their own clock.
    """
    cfg, device, dtype = predictor.cfg, predictor.device, predictor.dtype
    sensed_s = now_s if sensed_s is None else sensed_s
    regions, shifts, occupants, frames = [], [], [], []
    neighbour_rows: list[list[tuple[Tensor, Tensor, float]]] = []
    obstacle_rows: list[list[tuple[Tensor, Tensor, float]]] = []
    hosted_groups = {info.group_of[d] for d in drones}
    tracked = {g: _track_entities(view.tracks.get(g), sensed_s, predictor) for g in hosted_groups}
    mocap = mocap_predictions(view.states, sensed_s, predictor)  # every drone, from its motion-capture state
    rolled = rolled_plans({d: view.plans[d] for d in view.swarm if d in view.plans}, now_s, predictor)
    placed: dict[int, tuple[Pattern, Tensor]] = {}  # one region per target: drones forming it share it (pattern_batch)
    groups = {g: _GroupView.of(g, view, info, drones, mocap) for g in hosted_groups}
    predicted = {g: {d: rolled[d] if info.share_plans.get(g, True) and d in rolled else mocap.get(d)
                     for d in groups[g].members} for g in hosted_groups}
    ranked = {g: ranked_neighbours(groups[g].members, groups[g].positions, predicted[g], cfg) for g in hosted_groups}
    for drone in drones:
        state = view.states[drone]
        group = groups[info.group_of[drone]]
        target = view.target(drone, group.name)
        if id(target) not in placed:
            placed[id(target)] = (region_at(target, now_s), _centre_shift(target, now_s, cfg))
        region, shift = placed[id(target)]
        regions.append(region)
        shifts.append(shift)
        frames.append((state.frame_id, state.stamp_s))
        occupants.append(group.positions)
        entities = predicted[group.name]
        neighbour_rows.append([(entities[d][0], entities[d][1], info.radius.get(d, cfg.agent_radius))
                               for d in ranked[group.name][drone] if entities[d] is not None])
        # a drone is in reach when its height is within the bodies' reach of the heights this one passes through
        # (a landed drone is out of reach of the flying swarm, not of a drone descending next to it)
        z = float(state.position[2])
        goal_z = info.flight_height if target.height is None else target.height
        low, high = min(z, goal_z), max(z, goal_z)  # the heights it will pass through
        left = [d for d in group.left
                if low - _reach(info, cfg, d, drone) < view.states[d].position[2] < high + _reach(info, cfg, d, drone)]
        obstacle_rows.append(tracked[group.name] + [(mocap[d][0], mocap[d][1], info.radius.get(d, cfg.agent_radius))
                                                    for d in left])
    m = max(len(o) for o in occupants)
    occ = torch.full((len(drones), m, 2), PADDING_POSITION, device=device, dtype=dtype)
    occ_valid = torch.zeros(len(drones), m, dtype=torch.bool, device=device)
    for i, o in enumerate(occupants):
        occ[i, :len(o)] = torch.as_tensor(o, device=device, dtype=dtype)
        occ_valid[i, :len(o)] = True
    context = PlanningContext(
        pattern=pattern_batch(regions),
        occupants=occ,
        occupant_valid=occ_valid,
        neighbours=_pad(neighbour_rows, cfg.horizon, device, dtype),
        obstacles=_pad(obstacle_rows, cfg.horizon, device, dtype),
        # a moving pattern is scored where it will be at each rollout step, as in the batch simulator
        pattern_shift=torch.stack(shifts).to(device=device, dtype=dtype) if any(sh.any() for sh in shifts) else None,
    )
    own = _planar_means([view.states[d] for d in drones])
    state = torch.as_tensor(own, device=device, dtype=dtype).unsqueeze(1)
    return PlanningProblem(drones=tuple(drones), state=state, context=context, frames=tuple(frames))


def _centre_shift(target: GroupPattern, now_s: float, cfg: PlannerConfig) -> Tensor:
    """c(now + k dt) - c(now) for k = 1..H, m: [H, 2] float64 (zeros for a pattern that stays put)."""
    centres = torch.tensor([centre_at(target, now_s + k * cfg.dt) for k in range(cfg.horizon + 1)], dtype=torch.float64)
    return horizon_shift(centres, 0, cfg.horizon)


def _reach(info: SwarmInfo, cfg: PlannerConfig, a: str, b: str) -> float:
    """How close two drones' centres may come before their bodies touch, m."""
    return info.radius.get(a, cfg.agent_radius) + info.radius.get(b, cfg.agent_radius)


def _track_entities(tracks: ObstacleTracks | None, now_s: float, predictor: Predictor
                    ) -> list[tuple[Tensor, Tensor, float]]:
    if tracks is None or not tracks.tracks:
        return []
    x = np.stack([np.concatenate((t.position, t.velocity)) for t in tracks.tracks])
    cov = np.stack([np.asarray(t.covariance) + np.eye(4) * STATE_COVARIANCE_FLOOR for t in tracks.tracks])
    mean, cov_h = predictor.tracked(x, cov, np.full(len(x), max(0.0, now_s - tracks.stamp_s)))
    return [(mean[i], cov_h[i], t.radius) for i, t in enumerate(tracks.tracks)]


def mocap_predictions(states: Mapping[str, DroneState], now_s: float, predictor: Predictor
                      ) -> dict[str, tuple[Tensor, Tensor]]:
    """Each drone whose tracking is not lost, predicted over the horizon from its motion-capture state (over
    its age, then the horizon: eq:ukf_obstacle) -> {drone: (mean [H+1, 2] m, cov [H+1, 2, 2] m^2)}."""
    names = [d for d, s in states.items() if not s.lost]
    if not names:
        return {}
    elapsed = np.array([max(0.0, now_s - states[d].stamp_s) for d in names])
    mean, cov = predictor.tracked(*_planar_states([states[d] for d in names]), elapsed)
    return {d: (mean[i], cov[i]) for i, d in enumerate(names)}


class HostedPlanner:
    """GrfMppi for the drones a worker hosts, keeping each drone's warm start when the set changes."""

    def __init__(self, cfg: PlannerConfig, device: torch.device | str) -> None:
        self.planner = GrfMppi(cfg, device=device)
        self.order: tuple[str, ...] = ()

    def plan(self, problem: PlanningProblem) -> PlannerPlan:
        """One cycle of Algorithm 1 for problem.drones: controls [B, 1, nu], states [B, 1, H+1, nx]."""
        self._reorder(problem.drones)
        return self.planner.step(problem.state, problem.context)

    def retune(self, cfg: PlannerConfig) -> None:
        """Plan the next cycles with cfg's energy gains (a mission phase's), keeping the warm starts."""
        self.planner.retune(cfg)

    def warm_up(self, problem: PlanningProblem) -> None:
        """Plan `problem` once, keeping nothing of it but what a first cycle builds (GrfMppi.warm_up)."""
        self._reorder(problem.drones)
        self.planner.warm_up(problem.state, problem.context)

    def _reorder(self, drones: tuple[str, ...]) -> None:
        nominal = self.planner.nominal
        if drones == self.order or nominal is None:
            self.order = drones
            return
        kept = torch.zeros((len(drones), *nominal.shape[1:]), dtype=nominal.dtype, device=nominal.device)
        for i, drone in enumerate(drones):
            if drone in self.order:
                kept[i] = nominal[self.order.index(drone)]
        self.planner.nominal = kept
        self.order = drones


def next_height(current: float, target: float, dt_s: float, speed: float = CLIMB_SPEED_M_S) -> tuple[float, float]:
    """The setpoint height one cycle of dt_s on, moving from `current` towards `target` at most `speed`:
    (z m, vz m/s). The planner works in the plane; height changes (a planned descent) are this ramp."""
    step = max(-speed * dt_s, min(speed * dt_s, target - current))
    return current + step, step / dt_s


def _planned(plan: PlannerPlan, predictor: Predictor) -> tuple[np.ndarray, np.ndarray]:
    """Positions and velocities [B, H+1, 2] of the optimal sequences (step 0 = now), float64."""
    states = plan.states[:, 0].to(torch.float64)  # [B, H+1, nx]
    dynamics = predictor.cfg.dynamics
    return dynamics.position(states).cpu().numpy(), dynamics.velocity(states).cpu().numpy()


def setpoints(problem: PlanningProblem, plan: PlannerPlan, predictor: Predictor, *, cycle: int, tick: int | None,
              now_s: float, heights: Mapping[str, tuple[float, float]], planning_ms: float | None = None,
              planning_cpu_ms: float | None = None) -> list[Setpoint]:
    """The Setpoint of each planned drone; heights: drone -> (z m, vz m/s) of its setpoint (next_height);
    planning_ms, planning_cpu_ms: realtime, the cycle's wall and CPU time since it read the states
    (Setpoint.planning_ms, Setpoint.planning_cpu_ms).

    The setpoint is the plan half a step ahead (position and velocity midway between steps 0 and 1, the
    acceleration of that step): the drone holds one setpoint for a whole cycle, and the half-step reference
    makes its mean tracking error over the cycle zero, so it flies the plan.
    """
    positions, velocities = _planned(plan, predictor)
    half_p = (positions[:, 0] + positions[:, 1]) / 2
    half_v = (velocities[:, 0] + velocities[:, 1]) / 2
    accel = (velocities[:, 1] - velocities[:, 0]) / predictor.cfg.dt
    out = []
    for b, drone in enumerate(problem.drones):
        z, vz = heights[drone]
        frame_id, frame_stamp = problem.frames[b]
        out.append(Setpoint(drone=drone, cycle=cycle, tick=tick, stamp_s=now_s, frame_id=frame_id,
                            frame_stamp_s=frame_stamp, position=[half_p[b, 0], half_p[b, 1], z],
                            velocity=[half_v[b, 0], half_v[b, 1], vz], acceleration=[accel[b, 0], accel[b, 1], 0.0],
                            yaw=0.0, planning_ms=planning_ms, planning_cpu_ms=planning_cpu_ms))
    return out


def shared_plans(problem: PlanningProblem, plan: PlannerPlan, info: SwarmInfo, predictor: Predictor, *, worker: str,
                 cycle: int, tick: int | None, now_s: float, planner_hz: float,
                 heights: Mapping[str, tuple[float, float]]) -> list[Plan]:
    """The Plan each planned drone shares: the optimal trajectory [H+1, 3] (at its setpoint's height, heights as
    for `setpoints`) with a covariance growing along the horizon; worker: who planned it."""
    cfg = predictor.cfg
    positions, _ = _planned(plan, predictor)
    cov = predictor.own_covariance(len(problem.drones)).cpu().numpy()
    out = []
    for b, drone in enumerate(problem.drones):
        z, _ = heights[drone]
        traj3 = np.concatenate((positions[b], np.full((positions.shape[1], 1), z)), axis=1)
        cov3 = np.zeros((cov.shape[1], 3, 3))
        cov3[:, :2, :2] = cov[b]
        cov3[:, 2, 2] = predictor.neighbour_config.position_std ** 2
        out.append(Plan(drone=drone, group=info.group_of[drone], worker=worker, cycle=cycle, tick=tick, stamp_s=now_s,
                        dt_s=cfg.dt, trajectory=traj3, covariance=cov3, planner_hz=planner_hz))
    return out
