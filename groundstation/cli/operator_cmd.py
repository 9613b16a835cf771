"""Operator commands on a running mission: `gs status [--json]`, `gs kill`, `gs land`, `gs emergency`, `gs advance`.

Each queries the sequencer over the bus (gs/cmd/*). Without --connect or --zenoh-config they join the
hub of the `gs launch` running on this machine. Exit codes: 0 done; 1 nothing answered (no mission
running) or the sequencer refused; 2 bad arguments. Never a traceback.
"""

from __future__ import annotations

import dataclasses
import json
import socket
import threading
import time
from collections.abc import Sequence
from typing import Annotated, Optional

import typer
from rich.console import Console
from rich.markup import escape
from rich.table import Table

from groundstation.bus import keys
from groundstation.bus.codec import Payload
from groundstation.bus.payloads import (AdvanceCommand, CommandReply, DronesCommand, DroneStatus, KillCommand,
                                        OperatorCommand, StatusReport)
from groundstation.bus.query import call, reply_within
from groundstation.bus.session import close_quietly
from groundstation.errors import InputError
from groundstation.processes.common import BusOptions, ConnectOpt, ZenohConfigOpt
from groundstation.processes.hub_file import RunningLaunch, default_connect, hub_dir, running_launches
from groundstation.radio.latency import stages_line

_out = Console(highlight=False, soft_wrap=True)
_err = Console(stderr=True, highlight=False, soft_wrap=True)

TimeoutOpt = Annotated[float, typer.Option("--timeout", min=0.1, max=600,
                                           help="seconds to wait for the sequencer's answer")]
DronesArg = Annotated[Optional[list[str]], typer.Argument(metavar="[DRONE]...", help="drones (none: every drone)",
                                                          show_default=False)]


FALLBACK_HOST, FALLBACK_PORT = "127.0.0.1", 7447  # zenoh's own default port, where a hand-started hub may listen


def _bus(connect: list[str] | None, zenoh_config: str | None) -> BusOptions:
    endpoints = tuple(connect or ()) or (() if zenoh_config else default_connect())
    if not endpoints and not zenoh_config:
        # no launch here: the fallback port, and if nothing listens there, say so now rather than after --timeout
        try:
            socket.create_connection((FALLBACK_HOST, FALLBACK_PORT), timeout=1.0).close()
        except OSError:
            _err.print(f"[bold red]error:[/] no mission is running: no gs launch on this machine (none in "
                       f"{escape(str(hub_dir()))}) and nothing listens on tcp/{FALLBACK_HOST}:{FALLBACK_PORT} (start "
                       "one with `gs launch MISSION`, or give --connect)")
            raise typer.Exit(1) from None
        endpoints = (f"tcp/{FALLBACK_HOST}:{FALLBACK_PORT}",)
    return BusOptions.from_cli(endpoints, None, zenoh_config)


def _ask(bus: BusOptions, key: str, request: Payload | None, reply_type: type, timeout: float):
    """The sequencer's reply, or exit 1 with a message when nobody answers."""
    session = bus.open()
    deadline = time.monotonic() + timeout
    try:
        while True:  # a freshly joined session may not know the sequencer's queryables yet: ask until the deadline
            remaining = max(0.1, deadline - time.monotonic())
            # each try tells the sequencer what is left of the wait, so that its refusal still comes in time
            asked = (dataclasses.replace(request, wait_s=reply_within(remaining))
                     if isinstance(request, OperatorCommand) else request)
            answers = call(session, key, asked, reply_type, timeout=remaining)
            if answers or time.monotonic() >= deadline:
                break
            time.sleep(0.1)
    finally:
        # closing waits for every peer (about 10 s for a frozen one): the answer is printed meanwhile, and the
        # process exits once the close is done
        threading.Thread(target=close_quietly, args=(session,), name="close-session").start()
    for answer in answers:
        if answer.reply is not None:
            return answer.reply
    where = ", ".join(bus.connect) or bus.zenoh_config
    if answers and "timeout" in (answers[0].error or "").lower():
        _err.print(f"[bold red]error:[/] the sequencer did not answer {key} within {timeout:g} s: a command it had "
                   "not taken by then it drops, one it had begun (a kill waiting on a frozen worker) it finishes; "
                   "`gs status` shows which")
    elif answers:
        _err.print(f"[bold red]error:[/] {key}: {escape(answers[0].error or 'malformed reply')}")
    elif launch := next((r for r in _launches() if r.endpoint in bus.connect), None):
        _err.print(f"[bold red]error:[/] the sequencer of {escape(str(launch))} did not answer {key} within "
                   f"{timeout:g} s: its mission is starting, or has just ended")
    else:
        _err.print(f"[bold red]error:[/] no mission is running: nothing answered {key} on {escape(str(where))} "
                   f"within {timeout:g} s (start one with `gs launch MISSION`, or give --connect)")
    raise typer.Exit(1)


def _launches() -> list[RunningLaunch]:
    """The running launches, or none when their files cannot be read (the error above is the one to give)."""
    try:
        return running_launches()
    except InputError:
        return []


def _reply(reply: CommandReply) -> None:
    (_out if reply.ok else _err).print(escape(reply.message))
    if not reply.ok:
        raise typer.Exit(1)


def status_json(report: StatusReport) -> dict:
    """The `gs status --json` object: the fixed fields of shared/DESIGN.md, then the others."""
    return {
        "mission": report.mission,
        "phase": report.phase,
        "coverage": report.coverage,
        "drones": [{"name": d.name, "state": d.state, "position": [float(v) for v in d.position], "alive": d.alive,
                    "planner_hz": d.planner_hz, "latency_ms": d.latency_ms, "worker": d.worker, "ack_rate": d.ack_rate,
                    "link_errors": d.link_errors} for d in report.drones],
        "phase_index": report.phase_index,
        "uniformity": report.uniformity,
        "pattern_score": report.pattern_score,
        "stamp_s": report.stamp_s,
        "latency_stages": {st.stage: st.figures() for st in report.latency_stages},
        "clock": report.clock,
        "tick_timeouts": report.tick_timeouts,
        "geofence_holds": report.geofence_holds,
    }


def _checked(drones: Sequence[str], where: str) -> tuple[str, ...]:
    """Drone names the bus can carry; InputError (exit 2) naming the argument, before anything is asked."""
    try:
        return tuple(keys.check_name(drone, "drone") for drone in drones)
    except ValueError as exc:
        raise InputError(str(exc), where=where) from None


def _fraction(value: float | None) -> str:
    return "-" if value is None else f"{value:.3f}"


def _link(drone: DroneStatus) -> str:
    """The link column: its ack rate over the radio's last window (mocked radio), and errors (cflib)."""
    ack = "-" if drone.ack_rate is None else f"{drone.ack_rate:.2f}"
    return ack if not drone.link_errors else f"{ack} [red]{drone.link_errors} err[/]"


def status(
    as_json: Annotated[bool, typer.Option("--json", help="print the status as JSON (docs/cli.md)")] = False,
    connect: ConnectOpt = None,
    zenoh_config: ZenohConfigOpt = None,
    timeout: TimeoutOpt = 2.0,
) -> None:
    """Who is alive, the phase, coverage, planner rate and latency per drone."""
    report: StatusReport = _ask(_bus(connect, zenoh_config), keys.CMD_STATUS, None, StatusReport, timeout)
    if as_json:
        print(json.dumps(status_json(report), indent=2))
        return
    # every string below came over the bus: escaped, or "[/]" in a name is a rich MarkupError
    _out.print(f"mission {escape(report.mission)} ({report.clock} clock), phase {escape(str(report.phase))}: "
               f"coverage {_fraction(report.coverage)}, uniformity {_fraction(report.uniformity)}, "
               f"pattern score {_fraction(report.pattern_score)}")
    if report.clock == "lockstep":
        _out.print("lockstep: the sim waits for every planner; planner Hz counts their cycles per wall-clock second "
                   "(at the mission's planner rate the mission runs in real time), latency ms are sim time")
    if report.geofence_holds:
        _out.print(f"[yellow]geofence: {report.geofence_holds} time(s) a drone's setpoints left the arena and were "
                   "held at its edge (gs/events geofence names the drone)[/]")
    if report.tick_timeouts:
        _out.print(f"[yellow]lockstep: {report.tick_timeouts} tick(s) went on without every answer: from the first "
                   "one on, this run depends on the machine's speed (gs/events tick_timeout names who was missing)[/]")
    failing = [d for d in report.drones if d.link_errors]
    if failing:
        _out.print(f"[red]radio: {escape(', '.join(f'{d.name} ({d.link_errors})' for d in failing))} reported link "
                   "errors (gs/events link_error has the messages)[/]")
    table = Table("drone", "state", "position (m)", "alive", "planner Hz", "latency ms", "link ack", "worker")
    table.columns[2].no_wrap = table.columns[6].no_wrap = True
    for d in report.drones:
        table.add_row(escape(d.name), escape(d.state), " ".join(f"{v:+.2f}" for v in d.position),
                      "yes" if d.alive else "no", "-" if d.planner_hz is None else f"{d.planner_hz:.1f}",
                      "-" if d.latency_ms is None else f"{d.latency_ms:.1f}", _link(d), escape(d.worker or "-"))
    _out.print(table)
    if report.latency_stages:
        _out.print(stages_line(report.latency_stages))


def kill(
    agents: Annotated[list[str], typer.Argument(metavar="AGENT...", help="the drones to remove from the swarm")],
    crash: Annotated[bool, typer.Option("--crash", help="SIGKILL its worker instead of landing it: liveliness "
                                                        "drops, the Crazyflie watchdog lands it")] = False,
    connect: ConnectOpt = None,
    zenoh_config: ZenohConfigOpt = None,
    timeout: TimeoutOpt = 5.0,
) -> None:
    """Remove drones from the swarm: each lands (or, with --crash, its planner dies); the rest re-cover."""
    request = KillCommand(drones=_checked(agents, "AGENT"), mode="crash" if crash else "land",
                          wait_s=reply_within(timeout))
    _reply(_ask(_bus(connect, zenoh_config), keys.CMD_KILL, request, CommandReply, timeout))


def land(drones: DronesArg = None, connect: ConnectOpt = None, zenoh_config: ZenohConfigOpt = None,
         timeout: TimeoutOpt = 5.0) -> None:
    """Land these drones (none: every drone, which ends the mission)."""
    request = DronesCommand(drones=_checked(drones or (), "DRONE"), wait_s=reply_within(timeout))
    _reply(_ask(_bus(connect, zenoh_config), keys.CMD_LAND, request, CommandReply, timeout))


def emergency(drones: DronesArg = None, connect: ConnectOpt = None, zenoh_config: ZenohConfigOpt = None,
              timeout: TimeoutOpt = 5.0) -> None:
    """Cut the motors of these drones (none: every drone) at once."""
    request = DronesCommand(drones=_checked(drones or (), "DRONE"), wait_s=reply_within(timeout))
    _reply(_ask(_bus(connect, zenoh_config), keys.CMD_EMERGENCY, request, CommandReply, timeout))


def advance(connect: ConnectOpt = None, zenoh_config: ZenohConfigOpt = None, timeout: TimeoutOpt = 5.0) -> None:
    """End the current phase if its trigger is `operator`."""
    request = AdvanceCommand(wait_s=reply_within(timeout))
    _reply(_ask(_bus(connect, zenoh_config), keys.CMD_ADVANCE, request, CommandReply, timeout))
