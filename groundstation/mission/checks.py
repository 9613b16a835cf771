"""Checks of a mission that span fields, run after the schema has typed every value.

Each raises SchemaError(path, message) at the first problem it finds. The
pattern and planner checks hand their sections to the code that will use them
(groundstation.patterns.build_pattern, groundstation.planner.PlannerConfig),
so that a mission is checked by exactly the rules it will run under. They are
imported inside the checks: importing groundstation.mission (for its types)
does not pull in torch, loading a mission does.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Sequence

from drivers.uri import BROADCAST_ADDRESS, RadioUri
from groundstation.bus.keys import RESERVED_NAMES
from groundstation.errors import InputError
from groundstation.mission.declarative import SchemaError, format_path
from groundstation.mission.schema import (BUILTIN_ROBOT_TYPES, FIRMWARE_STOP_S, VEHICLE_DYNAMICS,
                                          DynamicObstacle, Mission, Phase, Radio, RadioLink, Robot, StaticObstacle,
                                          TimeoutTrigger, Vec4, WaypointTrigger)


def checked(mission: Mission) -> Mission:
    """`mission` after every cross-field check, with derived defaults filled in (the radios)."""
    check_arena(mission)
    check_clock(mission)
    check_names(mission)
    mission = with_radios(mission)
    mission = with_silence_land(mission)
    check_robots(mission)
    check_groups(mission)
    check_takeoff(mission)
    check_obstacles(mission)
    check_phases(mission)
    check_events(mission)
    mission = with_vehicle_dynamics(mission)
    mission = with_planner_step(mission)
    check_planner(mission)
    check_prediction(mission)
    return mission


def check_arena(m: Mission) -> None:
    a = m.arena
    if (a.size is None) == (a.bounds is None):
        raise SchemaError(("arena",), "give exactly one of size ([width, depth]) and bounds ([xmin, ymin, xmax, ymax])")
    if a.bounds is not None:
        xmin, ymin, xmax, ymax = a.bounds
        if not (xmin < xmax and ymin < ymax):
            raise SchemaError(("arena", "bounds"), f"expected xmin < xmax and ymin < ymax, found {list(a.bounds)}")
    if not a.floor < a.ceiling:
        raise SchemaError(("arena", "ceiling"), f"expected a ceiling above the floor ({a.floor:g} m), found {a.ceiling:g}")


def check_clock(m: Mission) -> None:
    if m.clock.physics_hz < m.clock.planner_hz:
        raise SchemaError(("clock", "physics_hz"),
                          f"expected at least planner_hz ({m.clock.planner_hz:g}), found {m.clock.physics_hz:g}")
    if m.drivers.sim and m.drivers.mocap.source == "sim" and m.drivers.mocap.rate_hz > m.clock.physics_hz:
        raise SchemaError(("drivers", "mocap", "rate_hz"),
                          f"expected at most clock.physics_hz ({m.clock.physics_hz:g}), found {m.drivers.mocap.rate_hz:g}")
    if m.drivers.mocap.source == "sim" and not m.drivers.sim:
        raise SchemaError(("drivers", "mocap", "source"), "mocap source 'sim' needs drivers.sim: true "
                                                          "(with real drones use source: external)")
    if m.clock.mode == "lockstep" and not m.drivers.sim:
        raise SchemaError(("clock", "mode"), "lockstep needs the sim to hold the clock (drivers.sim: true); "
                                             "real drones fly in wall-clock time: use mode: realtime")


def check_names(m: Mission) -> None:
    for section, names in (("robots", m.robots), ("groups", m.groups)):
        for name in names:
            if name in RESERVED_NAMES:
                raise SchemaError((section, name), f"{name!r} is reserved (a fixed chunk of the bus keys); choose another name")
    for robot in m.robots.values():
        if robot.group in RESERVED_NAMES:
            raise SchemaError(("robots", robot.name, "group"), f"{robot.group!r} is reserved; choose another group name")


def with_radios(m: Mission) -> Mission:
    """The mission with drivers.radio.radios filled in from the URIs when the file gives none."""
    if m.drivers.radio.radios is not None:
        ids = [r.id for r in m.drivers.radio.radios]
        for i, radio_id in enumerate(ids):
            if radio_id in ids[:i]:
                raise SchemaError(("drivers", "radio", "radios", i, "id"), f"dongle {radio_id} is listed twice")
        return m
    links: dict[int, RadioLink] = {}
    for robot in m.drones:
        uri = _uri(robot)
        links.setdefault(uri.dongle, RadioLink(id=uri.dongle, channel=uri.channel, datarate=uri.datarate))
    radio = dataclasses.replace(m.drivers.radio, radios=tuple(links[k] for k in sorted(links)))
    return dataclasses.replace(m, drivers=dataclasses.replace(m.drivers, radio=radio))


SILENCE_LAND_S = 1.0  # cflib's default land_after_silence_s: the firmware levels out at 0.5 s, stops at 2 s
SILENCE_PERIODS = 3
WATCHDOG_HOLD_S = 0.5


def with_silence_land(m: Mission) -> Mission:
    """drivers.radio.land_after_silence_s filled in (the file gives none): 1 s with real radios, never with the mock;
    refused when it is not 0 and under three planning periods or the firmware watchdog's 0.5 s: the manager checks
    it before a tick's setpoints come, so a drone streaming every tick already shows a period of silence."""
    radio = m.drivers.radio
    silence = radio.land_after_silence_s
    if silence is None:
        silence = SILENCE_LAND_S if radio.driver == "cflib" else 0.0
        radio = dataclasses.replace(radio, land_after_silence_s=silence)
        m = dataclasses.replace(m, drivers=dataclasses.replace(m.drivers, radio=radio))
    shortest = max(SILENCE_PERIODS * m.clock.dt_s, WATCHDOG_HOLD_S)
    if 0 < silence < shortest:
        where = ("drivers", "radio", "land_after_silence_s")
        if shortest >= FIRMWARE_STOP_S:
            raise SchemaError(where, f"{SILENCE_PERIODS} planning periods at clock.planner_hz {m.clock.planner_hz:g} "
                                     f"are {shortest:g} s, past the {FIRMWARE_STOP_S:g} s after which a Crazyflie "
                                     f"stops its motors: plan faster than {SILENCE_PERIODS / FIRMWARE_STOP_S:g} Hz, "
                                     "or give 0 (never)")
        raise SchemaError(where, f"expected 0 (never) or at least {shortest:g} s ({SILENCE_PERIODS} planning periods "
                                 f"at clock.planner_hz {m.clock.planner_hz:g}, and the firmware watchdog's "
                                 f"{WATCHDOG_HOLD_S:g} s), found {silence:g}: every streaming drone would be landed")
    return m


def check_robots(m: Mission) -> None:
    if not m.drones:
        raise SchemaError(("robots",), "every robot is disabled: enable at least one")
    last_port = m.drivers.udp_base_port + len(m.drones) - 1
    if last_port > 65535:
        raise SchemaError(("drivers", "udp_base_port"),
                          f"the {len(m.drones)} drones' CRTP-over-UDP ports would run to {last_port}, past 65535: "
                          f"give at most {65536 - len(m.drones)}")
    types = {**BUILTIN_ROBOT_TYPES, **m.robot_types}
    for name, robot_type in m.robot_types.items():
        battery = robot_type.battery
        if battery.voltage_critical >= battery.voltage_warning:
            raise SchemaError(("robot_types", name, "battery", "voltage_critical"),
                              f"expected a voltage under voltage_warning ({battery.voltage_warning:g} V), found "
                              f"{battery.voltage_critical:g} V: the drone would land before the operator is warned")
    radios = {r.id: r for r in _radios(m.drivers.radio)}
    seen_uri: dict[tuple, str] = {}
    seen_id: dict[tuple, str] = {}
    box = m.arena.box
    for robot in m.drones:
        where = ("robots", robot.name)
        if robot.type not in types:
            raise SchemaError(where + ("type",), f"unknown robot type {robot.type!r}; known: {', '.join(types)}")
        uri = _uri(robot)
        if uri.address == BROADCAST_ADDRESS:
            raise SchemaError(where + ("uri",), f"address {BROADCAST_ADDRESS:010X} is the broadcast address; "
                                                "give each drone its own")
        link = radios.get(uri.dongle)
        if link is None:
            raise SchemaError(where + ("uri",), f"dongle {uri.dongle} is not among drivers.radio.radios "
                                                f"(ids {', '.join(map(str, radios))})")
        if (uri.channel, uri.datarate) != (link.channel, link.datarate):
            raise SchemaError(where + ("uri",), f"dongle {uri.dongle} is on channel {link.channel} at {link.datarate}, "
                                                f"found channel {uri.channel} at {uri.datarate} (one dongle, one channel)")
        same_air = (uri.channel, uri.datarate, uri.address)
        if same_air in seen_uri:
            raise SchemaError(where + ("uri",), f"same channel, datarate and address as {seen_uri[same_air]} "
                                                f"({robot.uri}): both drones would take the same packets")
        seen_uri[same_air] = robot.name
        # packed poses go out on the channel's broadcast address, matched on the address's last byte
        same_id = (uri.channel, uri.datarate, uri.drone_id)
        if same_id in seen_id:
            raise SchemaError(where + ("uri",), f"the address's last byte {uri.drone_id:02X} is {seen_id[same_id]}'s "
                                                f"too, on the same channel and datarate: a Crazyflie takes the "
                                                f"external pose whose id is its address's last byte, so each would "
                                                f"fly on the other's pose; give each drone its own last byte")
        seen_id[same_id] = robot.name
        x, y, z = robot.initial_position
        if not _inside(box, x, y) or not m.arena.floor <= z <= m.arena.ceiling:
            raise SchemaError(where + ("initial_position",),
                              f"expected a point inside the arena (x {box[0]:g}..{box[2]:g}, y {box[1]:g}..{box[3]:g}, "
                              f"z {m.arena.floor:g}..{m.arena.ceiling:g} m), found {list(robot.initial_position)}")
    drones = m.drones
    for i, a in enumerate(drones):
        for b in drones[:i]:
            d = math.dist(a.initial_position[:2], b.initial_position[:2])
            limit = types[a.type].radius + types[b.type].radius
            if d < limit:
                raise SchemaError(("robots", a.name, "initial_position"),
                                  f"{d:.2f} m from {b.name}, closer than their collision distance {limit:.2f} m "
                                  f"(the sum of their radii)")
    r_max = max(types[r.type].radius for r in drones)
    hex_spacing = math.sqrt(2 * m.area_per_agent / math.sqrt(3))
    if hex_spacing < 2 * r_max:
        least = math.sqrt(3) / 2 * (2 * r_max) ** 2
        raise SchemaError(("area_per_agent",), f"{m.area_per_agent:g} m^2 per drone packs drones {hex_spacing:.2f} m apart "
                                               f"(hexagonal spacing), closer than their collision distance "
                                               f"{2 * r_max:.2f} m; give at least {least:.3f}")


def _uri(robot: Robot) -> RadioUri:
    """The robot's URI through the radio drivers' parser, which also checks the ranges (channel 0..125)."""
    try:
        return robot.radio_uri
    except InputError as exc:
        raise _from_input_error(exc, ("robots", robot.name, "uri")) from None


def _radios(radio: Radio) -> tuple[RadioLink, ...]:
    assert radio.radios is not None, "with_radios fills them in"
    return radio.radios


def _inside(box: Vec4, x: float, y: float) -> bool:
    return box[0] <= x <= box[2] and box[1] <= y <= box[3]


def check_groups(m: Mission) -> None:
    used = set(m.group_names)
    if m.groups:
        for robot in m.drones:
            if robot.group not in m.groups:
                raise SchemaError(("robots", robot.name, "group"),
                                  f"unknown group {robot.group!r}; groups: {', '.join(m.groups)}")
        for name in m.groups:
            if name not in used:
                raise SchemaError(("groups", name), "no enabled robot is in this group")


def check_takeoff(m: Mission) -> None:
    h = m.takeoff.height
    if not m.arena.floor < h <= m.arena.ceiling:
        raise SchemaError(("takeoff", "height"),
                          f"expected a height above the floor ({m.arena.floor:g}) and at most the ceiling "
                          f"({m.arena.ceiling:g}), found {h:g}")


def obstacle_bodies(m: Mission) -> list[tuple[str, str, int, StaticObstacle | DynamicObstacle]]:
    """(motion-capture body name, "static" or "dynamic", index in its list, record) of every obstacle, static
    first: its `name`, or static<i> / dynamic<i> (the sim's bodies and the tracker's catalog use these)."""
    return [(ob.name or f"{kind}{i}", kind, i, ob)
            for kind, records in (("static", m.obstacles.static), ("dynamic", m.obstacles.dynamic))
            for i, ob in enumerate(records)]


def check_body_names(m: Mission) -> None:
    """One rigid body per name: a drone and an obstacle (or two obstacles) of one name are one body to motion
    capture. gs validate passed them, and the sim and the tracker refused them at their start."""
    taken = {d.name: f"robots.{d.name}" for d in m.drones}
    for name, kind, i, _ in obstacle_bodies(m):
        if name in taken:
            raise SchemaError(("obstacles", kind, i, "name"), f"{name!r} is already the name of {taken[name]}: "
                                                              "motion capture needs one name per rigid body")
        taken[name] = f"obstacles.{kind}[{i}]"


def check_obstacles(m: Mission) -> None:
    check_body_names(m)
    box = m.arena.box
    types = {**BUILTIN_ROBOT_TYPES, **m.robot_types}
    for i, ob in enumerate(m.obstacles.static):
        where = ("obstacles", "static", i)
        if not _inside(box, *ob.centre):
            raise SchemaError(where + ("centre",), f"expected a point inside the arena, found {list(ob.centre)}")
        for robot in m.drones:
            d = math.dist(ob.centre, robot.initial_position[:2])
            if d < ob.radius + types[robot.type].radius:
                raise SchemaError(("robots", robot.name, "initial_position"),
                                  f"{d:.2f} m from static obstacle {i} ({ob.name or 'unnamed'}): inside it or touching it")
    for i, ob in enumerate(m.obstacles.dynamic):
        where = ("obstacles", "dynamic", i)
        if not _inside(box, *ob.centre):
            raise SchemaError(where + ("centre",), f"expected a point inside the arena, found {list(ob.centre)}")
        if math.hypot(*ob.direction) < 1e-9:
            raise SchemaError(where + ("direction",), f"expected a non-zero direction, found {list(ob.direction)}")
        if (ob.speed is None) == (ob.omega is None):
            raise SchemaError(where, "give exactly one of speed (peak, m/s) and omega (rad/s)")
        if ob.speed is not None and ob.amplitude == 0:
            raise SchemaError(where + ("speed",), "a speed needs a positive amplitude (omega = speed / amplitude)")
        for robot in m.drones:  # a drone waits on the floor for the takeoff: the obstacle must not sweep over it
            d = _segment_distance(robot.initial_position[:2], ob.centre, ob.direction, ob.amplitude)
            if d < ob.radius + types[robot.type].radius:
                raise SchemaError(("robots", robot.name, "initial_position"),
                                  f"{d:.2f} m from the path of dynamic obstacle {i} ({ob.name or 'unnamed'}): it "
                                  "would hit the drone waiting there")


def _segment_distance(point: Sequence[float], centre: Sequence[float], direction: Sequence[float],
                      amplitude: float) -> float:
    """Distance from `point` to the segment centre +- amplitude * unit(direction), which an oscillating obstacle
    sweeps."""
    norm = math.hypot(*direction)
    ux, uy = direction[0] / norm, direction[1] / norm
    px, py = point[0] - centre[0], point[1] - centre[1]
    s = max(-amplitude, min(amplitude, px * ux + py * uy))
    return math.hypot(px - s * ux, py - s * uy)


def check_phases(m: Mission) -> None:
    names: dict[str, int] = {}
    for i, phase in enumerate(m.phases):
        where = ("phases", i)
        if phase.name in names:
            raise SchemaError(where + ("name",), f"phase name {phase.name!r} is already used by phases[{names[phase.name]}]")
        names[phase.name] = i
        for group in phase.groups:
            if group not in m.group_names:
                raise SchemaError(where + ("groups", group), f"no enabled robot is in group {group!r}; "
                                                             f"groups: {', '.join(m.group_names)}")
        _check_placement(m, phase, where)
        if isinstance(phase.trigger, WaypointTrigger):
            for group in m.group_names:
                if phase.for_group(group).path is None:
                    raise SchemaError(where + ("trigger",), f"a waypoint trigger needs a path (group {group!r} has none)")
        if isinstance(phase.trigger, TimeoutTrigger) and phase.timeout_s is not None and phase.timeout_s < phase.trigger.after_s:
            raise SchemaError(where + ("timeout_s",), f"the safety cap ({phase.timeout_s:g} s) ends the phase before "
                                                      f"its trigger (after_s {phase.trigger.after_s:g} s)")
        _check_patterns(m, phase, where)


def _check_placement(m: Mission, phase: Phase, where: tuple) -> None:
    """centre or path, never both; a path needs a speed; a speed needs a path (its own or the phase's)."""
    parts = [(where, phase)] + [(where + ("groups", g), own) for g, own in phase.groups.items()]
    for part_where, part in parts:
        if part.centre is not None and part.path is not None:
            raise SchemaError(part_where, "give centre or path, not both (a path starts at its first point)")
        for k, (a, b) in enumerate(zip(part.path or (), (part.path or ())[1:]), start=1):
            if tuple(a) == tuple(b):
                raise SchemaError(part_where + ("path", k), f"repeats point {k - 1} ({list(a)}): a path moves "
                                                            "between distinct points")
    for group in m.group_names:
        own = phase.groups.get(group)
        placed = phase.for_group(group)
        if placed.path is not None and placed.speed is None:
            raise SchemaError(where + ("speed",), f"required with a path (group {group!r} follows one): "
                                                  "the speed of the centre along it, m/s")
        if own is not None and own.speed is not None and placed.path is None:
            raise SchemaError(where + ("groups", group, "speed"), "a speed needs a path to move along")
    if phase.speed is not None and all(phase.for_group(g).path is None for g in m.group_names):
        raise SchemaError(where + ("speed",), "a speed needs a path to move along")


def _check_patterns(m: Mission, phase: Phase, where: tuple) -> None:
    """Build each group's pattern with the pattern library and check that it stays inside the arena."""
    from groundstation.patterns import build_pattern

    box = m.arena.box
    for group in m.group_names:
        part = phase.for_group(group)
        own = phase.groups.get(group)
        desc_where = where + (("groups", group, "pattern") if own is not None and own.pattern is not None else ("pattern",))
        try:
            pattern = build_pattern(part.pattern, agents=len(m.group_members(group)), area_per_agent=m.area_per_agent,
                                    where=format_path(desc_where))
        except InputError as exc:
            raise _from_input_error(exc, desc_where) from None
        # where the pattern sits (an offset from its own geometry), and which field put it there
        placed_by = where + ("groups", group) if own is not None and (own.centre or own.path) else where
        if part.path is not None:
            placements = [(placed_by + ("path", k), point) for k, point in enumerate(part.path)]
        elif part.centre is not None:
            placements = [(placed_by + ("centre",), part.centre)]
        else:
            placements = [(desc_where, (0.0, 0.0))]
        xmin, ymin, xmax, ymax = pattern.bounds
        n = len(m.group_members(group))
        gap = 2 * max(m.robot_type(m.robots[d]).radius for d in m.group_members(group))
        fit = packing_bound(xmax - xmin, ymax - ymin, gap)
        if n > fit:
            raise SchemaError(desc_where, f"the pattern ({xmax - xmin:.3g} x {ymax - ymin:.3g} m across) cannot hold "
                                          f"{n} drones of group {group!r} {gap:g} m apart (their collision distance): "
                                          f"at most {fit} fit in it")
        for field, (cx, cy) in placements:
            reach = (xmin + cx, ymin + cy, xmax + cx, ymax + cy)
            if not (box[0] <= reach[0] and box[1] <= reach[1] and reach[2] <= box[2] and reach[3] <= box[3]):
                raise SchemaError(field, f"the pattern reaches x {reach[0]:.2f}..{reach[2]:.2f}, y {reach[1]:.2f}.."
                                         f"{reach[3]:.2f} m (group {group!r}, {n} drone{'' if n == 1 else 's'}), "
                                         f"outside the arena x {box[0]:g}..{box[2]:g}, y {box[1]:g}..{box[3]:g} m")


def packing_bound(width: float, height: float, gap: float) -> int:
    """The most points `gap` apart that fit in a width x height rectangle: Groemer's inequality for a convex region
    of area A and perimeter P, N <= 2A / (sqrt(3) gap^2) + P / (2 gap) + 1. A bound, so a pattern (which its
    bounding box holds) is refused only when its drones cannot form it without coming within collision distance."""
    return math.floor(2 * width * height / (math.sqrt(3) * gap * gap) + (width + height) / gap + 1)


def check_events(m: Mission) -> None:
    enabled = set(m.drone_names)
    killed: dict[str, int] = {}
    for i, event in enumerate(m.events):
        for k, name in enumerate(event.kill):
            where = ("events", i, "kill", k)
            if name not in enabled:
                known = "disabled" if name in m.robots else "not a robot of this mission"
                raise SchemaError(where, f"cannot kill {name!r}: {known}")
            if name in killed:
                raise SchemaError(where, f"{name!r} is already killed by events[{killed[name]}]")
            killed[name] = i
    if m.events and len(killed) == len(enabled):
        raise SchemaError(("events",), f"the events kill all {len(enabled)} enabled drones: leave at least one "
                                       "flying (`gs land` ends a mission)")


def with_vehicle_dynamics(m: Mission) -> Mission:
    """The mission with planner.dynamics.model set from its drones' vehicle (robot_types.<t>.vehicle).

    One planner section serves every drone, so the enabled drones fly one kind of vehicle; a
    model written in the file must be that vehicle's (VEHICLE_DYNAMICS).
    """
    types = {**BUILTIN_ROBOT_TYPES, **m.robot_types}
    vehicles = {r.name: types[r.type].vehicle for r in m.drones}
    first = m.drones[0]
    for robot in m.drones:
        if vehicles[robot.name] != vehicles[first.name]:
            raise SchemaError(("robots", robot.name, "type"),
                              f"a {vehicles[robot.name]} among {vehicles[first.name]}s ({first.name}): one mission "
                              "plans one kind of vehicle")
    model = VEHICLE_DYNAMICS[vehicles[first.name]]
    dynamics = m.planner.get("dynamics", {})
    if not isinstance(dynamics, dict):
        return m  # check_planner reports the bad section
    written = dynamics.get("model")
    if written is not None and written != model:
        raise SchemaError(("planner", "dynamics", "model"),
                          f"expected {model!r} (the drones are {vehicles[first.name]}s, robot type {first.type!r}), "
                          f"found {written!r}")
    if written is not None or model == VEHICLE_DYNAMICS["quadrotor"]:
        return m  # written and right, or the planner's default model: the section stays as the file has it
    return dataclasses.replace(m, planner={**m.planner, "dynamics": {"model": model, **dynamics}})


def with_planner_step(m: Mission) -> Mission:
    """planner.dt is one planning cycle, 1 / clock.planner_hz: filled in when not written, refused when written
    otherwise, since a worker moves its warm start and its neighbours' shared plans on one step per cycle."""
    period = m.clock.dt_s
    written = m.planner.get("dt")
    if written is None:
        return dataclasses.replace(m, planner={**m.planner, "dt": period})
    # to 1e-6: a file writes 1 / 30 Hz as 0.0333333
    if isinstance(written, (int, float)) and not isinstance(written, bool) and not math.isclose(written, period,
                                                                                                rel_tol=1e-6):
        raise SchemaError(("planner", "dt"), f"expected {period:.6g} s, one planning cycle (1 / clock.planner_hz, "
                                             f"{m.clock.planner_hz:g} Hz): a worker moves its warm start and its "
                                             f"neighbours' plans on one step per cycle; found {written!r}")
    return m  # right, or of a type check_planner reports


def check_planner(m: Mission) -> None:
    """Hand the planner section, and each phase's gains over it, to PlannerConfig, the class that will run them."""
    from groundstation.planner import PlannerConfig

    try:
        PlannerConfig.from_mapping(m.planner, where="planner").for_phases([p.planner for p in m.phases])
    except InputError as exc:
        raise _from_input_error(exc, ("planner",)) from None


def check_prediction(m: Mission) -> None:
    """Hand prediction.neighbours to NeighbourPredictionConfig, the class that will run it."""
    from groundstation.prediction import NeighbourPredictionConfig

    try:
        NeighbourPredictionConfig.from_mapping(m.prediction.neighbours)
    except InputError as exc:
        raise _from_input_error(exc, ("prediction",)) from None


def _from_input_error(exc: InputError, fallback: tuple) -> SchemaError:
    """The SchemaError for an InputError raised by patterns or planner code (its `where` is a field path)."""
    where = exc.where
    text = str(exc)
    message = text[len(where) + 2:] if where and text.startswith(f"{where}: ") else text
    return SchemaError(where if where else fallback, message)
