"""A one-paragraph account of a valid mission, for `gs validate` and the start of `gs launch`."""

from __future__ import annotations

from groundstation.mission.schema import Mission


def _plural(n: int, word: str) -> str:
    return f"{n} {word}{'' if n == 1 else 's'}"


def _gains(planner: dict) -> str:
    """E.g. "repulsion.gain, boundary.margin": the gains a phase's planner section changes."""
    return ", ".join(f"{section}.{name}" for section, values in planner.items() for name in values)


def describe(m: Mission) -> str:
    """E.g. "aero (mission_files/aero.yaml) is valid: 15 drones in 1 group on 3 radios (mock) ..."."""
    xmin, ymin, xmax, ymax = m.arena.box
    groups = m.group_names
    group_text = (_plural(len(groups), "group") if groups != ("default",) else "1 group") + (
        f" ({', '.join(f'{g}: {len(m.group_members(g))}' for g in groups)})" if len(groups) > 1 else "")
    radios = m.drivers.radio.radios or ()
    backend = "sim" if m.drivers.sim else "real drones"
    phases = ", ".join(f"{p.name} ({p.trigger.type}{f', cap {p.timeout_s:g} s' if p.timeout_s else ''}"
                       f"{f', own {_gains(p.planner)}' if p.planner else ''})" for p in m.phases)
    kills = sum(len(e.kill) for e in m.events)
    events = (f"{_plural(len(m.events), 'event')} removing {_plural(kills, 'drone')}" if m.events else "no events")
    obstacles = (f"{len(m.obstacles.static)} static and {len(m.obstacles.dynamic)} dynamic obstacles"
                 if m.obstacles.static or m.obstacles.dynamic else "no obstacles")
    silent_s = m.drivers.radio.land_after_silence_s
    silence = f"; the radio lands a drone after {silent_s:g} s without setpoints" if silent_s else ""
    return (f"{m.name} ({m.source}) is valid: {_plural(len(m.drones), 'drone')} in {group_text} on "
            f"{_plural(len(radios), 'radio')} ({m.drivers.radio.driver}), {backend} with {m.drivers.mocap.source} "
            f"mocap at {m.drivers.mocap.rate_hz:g} Hz; arena x {xmin:g}..{xmax:g}, y {ymin:g}..{ymax:g}, "
            f"z {m.arena.floor:g}..{m.arena.ceiling:g} m; {m.clock.mode} clock, planner {m.clock.planner_hz:g} Hz, "
            f"physics {m.clock.physics_hz:g} Hz; takeoff to {m.takeoff.height:g} m; "
            f"{_plural(len(m.phases), 'phase')}: {phases}; {events}; {obstacles}; "
            f"{m.area_per_agent:g} m^2 per drone; on worker death: {m.workers.on_death}{silence}.")
