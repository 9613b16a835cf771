"""`gs launch MISSION`: start every process of a mission on one machine and supervise them (docs/runtime.md).

The launcher validates the mission (exit 2 before anything starts), picks a free 127.0.0.1 port for
the hub, spawns sim, radio, tracker, the planner workers (one per drone, or --workers-per-process
drones each), the sequencer and the dashboard (not with --headless, unless --record: then it only
records), each with --connect to the hub, each forked from the launcher once it has imported their
code (`--spawn exec`: each a new interpreter; groundstation.processes.forked says why). With a
dashboard the sim also waits for its token gs/alive/dashboard before its first tick, so that the
recording holds the whole mission (--wait-for adds processes joining from outside). Then it opens
the hub session (listening on that port), serves gs/launch/kill/<worker> (SIGKILL of a worker process:
a crash kill the sequencer asked for) and shows the mission's progress.

It ends when the sequencer does (its exit code is the mission's: 0 completed). Ctrl-C (or SIGTERM)
asks the sequencer to land every drone, waits for it, then stops the other processes (SIGTERM, then
SIGKILL after a grace period); a second Ctrl-C stops them at once. A child that dies unexpectedly
(the sim, radio, tracker or sequencer; a worker that exits with an error) makes the launch exit 1.
A worker killed by a signal is a crash the mission's policy handles (land or redispatch).
Children run in their own session (a terminal's Ctrl-C reaches only the launcher) and get SIGTERM
if the launcher itself dies (Linux parent-death signal), so none is left behind.
"""

from __future__ import annotations

import logging
import math
import os
import signal
import socket
import subprocess
import sys
import threading
import time
from dataclasses import dataclass, replace
from functools import partial
from itertools import zip_longest
from pathlib import Path

from rich.console import Console
from rich.markup import escape
from rich.progress import BarColumn, Progress, TextColumn

from groundstation.bus import keys
from groundstation.bus.payloads import CommandReply, DronesCommand, Event, LatencyStage, PhaseUpdate, StatusReport
from groundstation.bus.query import call, reply_within, serve
from groundstation.bus.session import close_quietly, free_tcp_port, open_session, split_endpoint
from groundstation.bus.subscriber import subscribe
from groundstation.errors import InputError
from groundstation.mission import Mission, load_mission
from groundstation.planner import PlannerConfig
from groundstation.processes.common import resolve_lockstep, setup_logging
from groundstation.processes.forked import ForkedProcess, die_with_parent, fork_available, prepare_launcher, run_gs
from groundstation.processes.hub_file import register, running_launches
from groundstation.radio.latency import stages_line

log = logging.getLogger("gs.launch")

STOP_GRACE_S = 15.0  # SIGTERM -> SIGKILL (a loaded 2-core machine takes its time)
LAND_WAIT_S = 60.0  # wall time Ctrl-C waits for the sequencer to land everyone
LAND_CALL_S = 5.0  # wall time Ctrl-C waits for the sequencer to take the land
POLL_S = 0.1
CORE_PROCESSES = ("sim", "radio", "tracker", "sequencer")


@dataclass(frozen=True)
class LaunchOptions:
    mission: str
    summary: str | None = None
    headless: bool = False  # no dashboard window; with record, the dashboard still runs and only records
    record: str | None = None  # the dashboard's .rrd (--record PATH)
    lockstep: bool | None = None
    device: str = "cpu"
    workers_per_process: int = 1
    workers: int | None = None  # worker processes to spawn; default: enough for every drone
    spare_workers: int = 0  # extra worker processes with no drone: the redispatch policy hands drones to them
    samples: int | None = None
    horizon: int | None = None
    listen: str | None = None  # hub endpoint, default tcp/127.0.0.1:<free port>
    log_dir: str | None = None
    worker_wait_s: float = 60.0
    timeout_s: float | None = None  # wall-clock limit of the whole mission (then land and stop)
    log_level: str = "info"
    spawn: str | None = None  # fork or exec (check_spawn; groundstation.processes.forked); None: what suits here
    wait_for: tuple[str, ...] = ()  # processes joining from outside (gs/alive/<name>) the sim's first tick waits for


@dataclass
class Child:
    name: str
    args: list[str]  # of `gs`
    log_path: Path
    process: subprocess.Popen | ForkedProcess | None = None
    intended_kill: bool = False
    reported: bool = False

    @property
    def argv(self) -> list[str]:
        """The command line that runs it in an interpreter of its own (--spawn exec)."""
        return [sys.executable, "-m", "groundstation.cli.main", *self.args]

    @property
    def is_worker(self) -> bool:
        return self.name not in CORE_PROCESSES and self.name != "dashboard"


def worker_slices(mission: Mission, per_process: int, processes: int | None) -> list[tuple[str, ...]]:
    """The drones each spawned worker process plans from the start, per_process each.

    Group by group (a worker of one group hears only that group's plans), and within a group dealt over
    its Crazyradios in turn: a worker puts its drones' setpoints together, and a radio sends one packet
    at a time (about 1 ms each at 2M), so five setpoints on one radio wait 0-4 ms where five over three
    radios wait 0-1 ms. processes limits how many are spawned (the drones beyond them wait for workers
    that join later).
    """
    if per_process < 1:
        raise InputError(f"expected at least 1, found {per_process}", where="--workers-per-process")
    order: list[str] = []
    for group in mission.group_names:
        by_radio: dict[int, list[str]] = {}
        for robot in mission.drones:
            if robot.group == group:
                by_radio.setdefault(robot.radio_uri.dongle, []).append(robot.name)
        order += [name for turn in zip_longest(*by_radio.values()) for name in turn if name is not None]
    needed = math.ceil(len(order) / per_process)
    count = needed if processes is None else processes
    if count < 0:
        raise InputError(f"expected 0 or more, found {count}", where="--workers")
    return [tuple(order[i * per_process:(i + 1) * per_process]) for i in range(count)]


def check_spawn(spawn: str | None, device: str = "cpu") -> str:
    """--spawn: fork or exec; None: fork where this platform can (forked.fork_available) and the planners run on the
    CPU, else exec (checking a CUDA device initialises CUDA in the launcher, which its forked children cannot use)."""
    cuda = device.startswith("cuda")
    if spawn is None:
        return "fork" if fork_available() and not cuda else "exec"
    if spawn not in ("fork", "exec"):
        raise InputError(f"expected fork or exec, found {spawn!r}", where="--spawn")
    if spawn == "fork" and not fork_available():
        raise InputError("fork needs Linux (os.fork and os.pidfd_open); use exec", where="--spawn")
    if spawn == "fork" and cuda:
        raise InputError(f"fork with --device {device}: the launcher's check of the device initialises CUDA, "
                         "which its forked children could not use; use exec (the default with a CUDA device)",
                         where="--spawn")
    return spawn


def check_wait_for(names: str) -> tuple[str, ...]:
    """--wait-for: comma-separated process names, each one chunk of gs/alive/<name>."""
    try:
        return tuple(keys.check_name(n.strip(), "process") for n in names.split(",") if n.strip())
    except ValueError as exc:
        raise InputError(str(exc), where="--wait-for") from None


def check_hub_endpoint(endpoint: str) -> str:
    """--listen: tcp/HOST:PORT that this machine can bind, checked before any child is started (the children are
    forked before the launcher's session opens, and would all be told to connect to it)."""
    protocol, host, port = split_endpoint(endpoint, "--listen")
    if protocol != "tcp" or not port:
        raise InputError(f"expected tcp/HOST:PORT with a port the processes can connect to, found {endpoint!r}",
                         where="--listen")
    try:
        with socket.socket(socket.AF_INET6 if ":" in host else socket.AF_INET, socket.SOCK_STREAM) as probe:
            probe.setsockopt(socket.SOL_SOCKET, socket.SO_REUSEADDR, 1)
            probe.bind((host.strip("[]"), port))
    except OSError as exc:
        raise InputError(f"cannot listen on {endpoint}: {exc.strerror or exc}", where="--listen") from None
    return endpoint


def realtime_advice(drones: int, processes: int, samples: int, cores: int) -> str | None:
    """What to say before a wall-clock run whose worker processes outnumber what the machine's cores can turn
    around in a planning period (more than cores + 1), else None. Measured on 2 cores (docs/results.md,
    "Wall-clock mode"): 15 processes of one drone held 3-6 Hz; 3 processes of 5 drones at K = 256 held 10 Hz."""
    if processes <= cores + 1:
        return None
    per_process = math.ceil(drones / (cores + 1))
    fewer = " --samples 256" if samples > 256 else ""
    return (f"wall-clock mode with {processes} worker processes on {cores} CPU cores: the planners will miss "
            f"their cycles. Batch the drones: --workers-per-process {per_process}{fewer} "
            f"(docs/results.md, \"Wall-clock mode\")")


class Launcher:
    def __init__(self, mission: Mission, options: LaunchOptions) -> None:
        self.mission, self.options = mission, options
        # soft_wrap: a line piped to a file or a log stays one line (rich wraps at 80 columns off a terminal)
        self.console = Console(stderr=True, highlight=False, soft_wrap=True)
        self.endpoint = options.listen or f"tcp/127.0.0.1:{free_tcp_port()}"
        stamp = time.strftime("%Y%m%d-%H%M%S")
        self.log_dir = Path(options.log_dir or Path("results") / "logs" / f"{mission.name}-{stamp}-{os.getpid()}")
        self.children: list[Child] = []
        self.lock = threading.Lock()
        self.stop_requests = 0
        self.failure: str | None = None
        self.recording: Path | None = None  # the dashboard's .rrd, once plan_children chose it

    # -- children ---------------------------------------------------------------------------------
    def plan_children(self) -> None:
        o, path = self.options, self.options.mission
        bus = ["--connect", self.endpoint, "--log-level", o.log_level]
        clock = [] if o.lockstep is None else ["--lockstep" if o.lockstep else "--realtime"]
        dashboard = o.record is not None or not o.headless
        # the sim's default start set, plus the dashboard (its recording then starts before the first tick) and
        # whoever joins from outside and must see the mission from its start (--wait-for)
        extra = (["dashboard"] if dashboard else []) + list(o.wait_for)
        waits = ["--wait-for", ",".join(["radio", "tracker", "sequencer", *extra])] if extra else []
        # real drones (drivers.sim: false): the room is real and a mocap bridge publishes mocap/frame
        specs = [("sim", ["sim", path, *bus, *clock, *waits])] if self.mission.drivers.sim else []
        specs += [("radio", ["radio", path, *bus, *clock]),
                  ("tracker", ["tracker", path, *bus, *clock])]
        slices = worker_slices(self.mission, o.workers_per_process, o.workers)
        slices += [()] * o.spare_workers
        for i, drones in enumerate(slices, start=1):
            args = ["worker", "--mission", path, "--worker-id", f"w{i}", "--device", o.device,
                    "--workers-per-process", str(o.workers_per_process), *bus, *clock]
            for d in drones:
                args += ["--drone", d]
            if o.samples is not None:
                args += ["--samples", str(o.samples)]
            if o.horizon is not None:
                args += ["--horizon", str(o.horizon)]
            # realtime: the workers take turns over the planning period rather than all planning at once
            args += ["--phase", f"{(i - 1) / len(slices):.4f}"]
            specs.append((f"w{i}", args))
        seq = ["sequencer", path, *bus, *clock, "--worker-wait-s", str(o.worker_wait_s)]
        if o.summary:
            seq += ["--summary", o.summary]
        specs.append(("sequencer", seq))
        if dashboard:
            self.recording = self._recording_path()
            record = [] if self.recording is None else ["--record", str(self.recording)]
            specs.append(("dashboard", ["dashboard", "--mission", path, "--connect", self.endpoint, *record]))
        self.children = [Child(name, args, self.log_dir / f"{name}.log") for name, args in specs]

    def _recording_path(self) -> Path | None:
        """The dashboard's .rrd: --record's, or with no display one named here, so that the launcher's own output
        says where the mission went (the dashboard's log is not where a first user looks); None: a viewer opens."""
        from groundstation.dashboard.viewer import default_recording_path, has_display

        if self.options.record is not None:
            return Path(self.options.record)
        return None if has_display() else default_recording_path(self.mission.name)

    def spawn(self) -> None:
        """Start every child: forked (run `prepare_launcher` first) or each in a new interpreter (--spawn).
        Called before the launcher opens its session or starts a thread: both forks (os.fork, Popen's
        preexec_fn) copy only the calling thread."""
        self.log_dir.mkdir(parents=True, exist_ok=True)
        env = {**os.environ, "PYTHONUNBUFFERED": "1"}
        fork = check_spawn(self.options.spawn, self.options.device) == "fork"
        for child in self.children:
            if fork:
                child.process = ForkedProcess(partial(run_gs, child.args), child.log_path, child.name)
                continue
            with open(child.log_path, "wb") as out:
                child.process = subprocess.Popen(child.argv, stdin=subprocess.DEVNULL, stdout=out,
                                                 stderr=subprocess.STDOUT, env=env, start_new_session=True,
                                                 preexec_fn=die_with_parent)

    def child_named(self, name: str) -> Child | None:
        return next((c for c in self.children if c.name == name), None)

    def stop_children(self) -> None:
        """SIGTERM every living child (the dashboard and sequencer first, the sim last), SIGKILL stragglers."""
        living = [c for c in reversed(self.children) if c.process is not None and c.process.poll() is None]
        for child in living:
            child.process.send_signal(signal.SIGTERM)
        deadline = time.monotonic() + STOP_GRACE_S
        for child in living:
            try:
                child.process.wait(max(0.0, deadline - time.monotonic()))
            except subprocess.TimeoutExpired:
                log.warning("%s did not stop within %.0f s: SIGKILL", child.name, STOP_GRACE_S)
                child.process.kill()
                child.process.wait()

    # -- bus side ---------------------------------------------------------------------------------
    def _kill_worker(self, key: str, _request: None) -> CommandReply:
        worker = keys.worker_of(key)
        child = self.child_named(worker)
        if child is None or not child.is_worker or child.process is None:
            return CommandReply(ok=False, message=f"worker {worker} was not started by this launch")
        if child.process.poll() is not None:
            return CommandReply(ok=False, message=f"worker {worker} has already exited")
        child.intended_kill = True
        child.process.kill()
        return CommandReply(ok=True, message=f"worker {worker} (pid {child.process.pid}) killed", drones=())

    def _request_stop(self, signum: int, _frame: object) -> None:
        self.stop_requests += 1
        if self.stop_requests > 1:
            self.console.print("[bold]second stop request: stopping every process now[/]")

    # -- supervision ------------------------------------------------------------------------------
    def _check_children(self, finished: bool) -> int | None:
        """The sequencer's exit code once it exited; records unexpected deaths (finished: the sequencer
        announced the end of the mission, so its exit is expected)."""
        for child in self.children:
            rc = child.process.poll() if child.process is not None else None
            if rc is None or child.reported:
                continue
            child.reported = True
            if child.name == "sequencer":
                if not finished:
                    self.failure = (f"the sequencer exited with code {rc} before the mission ended "
                                    f"(log: {child.log_path})")
                    self.console.print(f"[bold red]{self.failure}[/]")
                continue
            if child.is_worker and child.intended_kill:
                self.console.print(f"worker {child.name} killed as asked (gs kill --crash): its killed drones leave "
                                   f"the swarm; any others follow the mission's policy "
                                   f"({self.mission.workers.on_death})")
                continue
            if child.is_worker and rc < 0:
                self.console.print(f"worker {child.name} killed by signal {-rc}: the mission's policy "
                                   f"({self.mission.workers.on_death}) takes over its drones")
                continue
            if child.name == "dashboard":
                self.console.print(f"[yellow]the dashboard exited ({rc}); see {child.log_path}[/]")
                continue
            self.failure = f"{child.name} exited unexpectedly with code {rc} (log: {child.log_path})"
            self.console.print(f"[bold red]{self.failure}[/]")
        seq = self.child_named("sequencer")
        return None if seq.process.poll() is None else seq.process.returncode

    def _sequencer_exit(self) -> None:
        """The sequencer finished the mission: let it exit (within moments; SIGTERM if it hangs)."""
        process = self.child_named("sequencer").process
        try:
            process.wait(STOP_GRACE_S)
        except subprocess.TimeoutExpired:
            log.warning("the sequencer finished but did not exit: SIGTERM")
            process.terminate()
            process.wait()

    def _land_everyone(self, session) -> None:
        answers = call(session, keys.CMD_LAND, DronesCommand(drones=(), wait_s=reply_within(LAND_CALL_S)),
                       CommandReply, timeout=LAND_CALL_S)
        message = next((a.reply.message for a in answers if a.reply is not None), "the sequencer did not answer")
        self.console.print(f"landing: {escape(message)}")

    def run(self) -> int:
        self.plan_children()
        self.spawn()
        hub: Path | None = None
        session = None
        previous = {sig: signal.signal(sig, self._request_stop) for sig in (signal.SIGINT, signal.SIGTERM)}
        try:
            session = open_session(listen=[self.endpoint])
            try:
                others = running_launches()
            except InputError as exc:  # not this launch's to mend: it still registers its own hub
                others = []
                self.console.print(f"[yellow]{escape(str(exc))}[/]")
            hub = register(self.endpoint, self.mission.name)
            workers = sum(c.is_worker for c in self.children)
            self.console.print(f"{self.mission.name}: {len(self.mission.drone_names)} drones, "
                               f"{workers} worker processes; hub {self.endpoint}; logs in {self.log_dir}")
            for other in others:
                self.console.print(f"[yellow]another launch runs: {escape(str(other))}; gs status, kill, land ... need "
                                   f"--connect while both run (this one: --connect {self.endpoint})[/]")
            if self.recording is not None:
                self.console.print(("" if self.options.record else "no display: ") +
                                   f"the dashboard records to {self.recording}")
            if not resolve_lockstep(self.options.lockstep, self.mission.clock.mode):
                samples = self.options.samples or PlannerConfig.from_mapping(self.mission.planner).samples
                advice = realtime_advice(len(self.mission.drone_names), workers, samples, os.cpu_count() or 1)
                if advice is not None:
                    self.console.print(f"[yellow]{advice}[/]")
            qbl = serve(session, "gs/launch/kill/*", None, self._kill_worker, logger=log)
            code = self._supervise(session)
            qbl.undeclare()
            return code
        finally:
            self.stop_children()
            if self.recording is not None and self.recording.exists():  # complete now that the dashboard stopped
                from groundstation.dashboard.viewer import how_to_open

                self.console.print(f"the dashboard's recording: {how_to_open(self.recording)}")
            if session is not None:
                close_quietly(session)
            if hub is not None:
                hub.unlink(missing_ok=True)
            for sig, handler in previous.items():
                signal.signal(sig, handler)

    def _supervise(self, session) -> int:
        progress = MissionProgress(self.mission, self.console)
        subs = [subscribe(session, keys.MISSION_PHASE, PhaseUpdate, progress.on_phase, logger=log),
                subscribe(session, keys.STATUS, StatusReport, progress.on_status, logger=log),
                subscribe(session, keys.EVENTS, Event, progress.on_event, logger=log)]
        started = time.monotonic()
        landing_since: float | None = None
        try:
            with progress:
                while True:
                    code = self._check_children(progress.finished.is_set())
                    if code is not None:
                        break
                    if progress.finished.is_set():
                        self._sequencer_exit()
                        code = 0 if progress.completed else 1  # the mission's result, whatever the exit took
                        break
                    if self.stop_requests > 1 or (landing_since is not None
                                                  and time.monotonic() - landing_since > LAND_WAIT_S):
                        return 130 if self.stop_requests else 1
                    if landing_since is None and (self.stop_requests or self.failure or (
                            self.options.timeout_s and time.monotonic() - started > self.options.timeout_s)):
                        if self.options.timeout_s and not self.stop_requests and not self.failure:
                            self.failure = f"the mission ran over --timeout {self.options.timeout_s:g} s"
                            self.console.print(f"[bold red]{self.failure}[/]")
                        landing_since = time.monotonic()
                        self._land_everyone(session)
                    time.sleep(POLL_S)
        finally:
            for sub in subs:
                sub.undeclare()
        if self.stop_requests:
            return 130
        if self.failure:
            return 1
        if progress.latency_stages:  # wall-clock mode: where the latency went, as gs status shows it
            self.console.print(stages_line(progress.latency_stages))
        self.console.print(f"mission {self.mission.name} {'completed' if code == 0 else 'did not complete'}"
                           + (f"; summary in {self.options.summary}" if self.options.summary else ""))
        return code


class MissionProgress:
    """Per-phase progress on the terminal: one bar per phase (coverage), events as lines."""

    def __init__(self, mission: Mission, console: Console) -> None:
        self.mission = mission
        self.progress = Progress(TextColumn("{task.description}"), BarColumn(), TextColumn("{task.fields[info]}"),
                                 console=console, transient=False)
        self.tasks = [self.progress.add_task(f"phase {p.name}", total=1.0, info="pending", start=False)
                      for p in mission.phases]
        self.current: int | None = None
        self.finished = threading.Event()  # the sequencer published mission_completed
        self.completed = False  # ... and said the mission completed
        self.latency_stages: tuple[LatencyStage, ...] = ()  # wall-clock mode: the newest status's

    def __enter__(self) -> MissionProgress:
        self.progress.start()
        return self

    def __exit__(self, *exc: object) -> None:
        self.progress.stop()

    def on_phase(self, _key: str, phase: PhaseUpdate) -> None:
        if 0 <= phase.index < len(self.tasks):
            self.current = phase.index
            self.progress.start_task(self.tasks[phase.index])
            self.progress.update(self.tasks[phase.index], info=f"{phase.trigger}: started")

    def on_status(self, _key: str, status: StatusReport) -> None:
        if status.latency_stages:
            self.latency_stages = status.latency_stages
        if self.current is None or status.coverage is None or status.phase_index != self.current:
            return
        alive = sum(1 for d in status.drones if d.alive)
        self.progress.update(self.tasks[self.current], completed=min(1.0, status.coverage),
                             info=f"coverage {status.coverage:.2f}, {alive} drones planned")

    def on_event(self, _key: str, event: Event) -> None:
        if event.kind == "mission_completed":
            self.completed = event.data.get("completed") is True
            self.finished.set()
        if event.kind == "phase_ended" and isinstance(event.data.get("index"), int):
            index = event.data["index"]
            self.current = None
            coverage = event.data.get("coverage")
            # event.data is free JSON from the bus: rendered as rich markup, "[/]" killed the progress thread
            shown = f"{coverage:.3f}" if isinstance(coverage, (int, float)) and not isinstance(coverage, bool) else "-"
            self.progress.update(self.tasks[index], completed=1.0,
                                 info=f"{escape(str(event.data.get('ended_by')))}, coverage {shown}")
        elif event.kind in ("kill", "worker_lost", "redispatch", "drone_lost", "crash", "emergency",
                            "mission_completed", "watchdog", "planner_slow", "tick_timeout", "geofence",
                            "workers_missing", "land", "link_error"):
            self.progress.console.print(f"{event.kind}: {escape(event.message)}")


def run(options: LaunchOptions) -> int:
    """gs launch: validate (InputError -> exit 2 before anything starts), then spawn and supervise."""
    options = replace(options, spawn=check_spawn(options.spawn, options.device))
    if options.spawn == "fork":
        prepare_launcher()
    mission = load_mission(options.mission)
    worker_slices(mission, options.workers_per_process, options.workers)  # refuse bad counts early
    setup_logging(options.log_level)
    return Launcher(mission, options).run()


