"""The dashboard process: open the bus, find the mission, point a recording at its outputs, record.

    from groundstation.dashboard import BusOptions, run_dashboard     # BusOptions: groundstation.processes.common's
    run_dashboard(BusOptions(connect=("tcp/127.0.0.1:7447",)), record="run.rrd")   # blocks until Ctrl-C / stop

or, to hold it in a `with` block (tests, or a launcher that runs it on a thread):

    with Dashboard(BusOptions(connect=...), mission="mission_files/aero.yaml", record=path) as dash:
        dash.recorder.wait_for(lambda logged: logged.get("state", 0) >= 30, timeout=10)

It only subscribes (and, once subscribed, holds the token gs/alive/dashboard: a sim started by
`gs launch` waits for it before its first tick): attaching to a running mission and detaching (Ctrl-C)
never disturbs it.
"""

from __future__ import annotations

import logging
import signal
import threading
from pathlib import Path
from typing import Callable

import rerun as rr
import torch
import zenoh

from groundstation.bus import keys
from groundstation.bus.payloads import MissionFile, StatusReport
from groundstation.bus.query import call
from groundstation.bus.session import close_quietly
from groundstation.dashboard.blueprint import build_blueprint
from groundstation.dashboard.recorder import Recorder
from groundstation.dashboard.settings import DrawSettings
from groundstation.dashboard.urls import DEFAULT_GRPC_PORT, DEFAULT_WEB_PORT
from groundstation.dashboard.viewer import Outputs, open_outputs
from groundstation.errors import InputError
from groundstation.mission import load_mission, load_mission_text
from groundstation.mission.schema import Mission
from groundstation.processes.common import BusOptions

log = logging.getLogger("groundstation.dashboard")

APPLICATION_ID = "groundstation"
PROCESS_NAME = "dashboard"  # its liveliness token gs/alive/dashboard (keys.process_alive)
MISSION_QUERY_TIMEOUT_S = 1.0


def fetch_mission(session: zenoh.Session, timeout: float = MISSION_QUERY_TIMEOUT_S) -> Mission | None:
    """The mission the sequencer serves on mission/file, or None when nobody serves it (yet) or it is unreadable."""
    for answer in call(session, keys.MISSION_FILE, None, MissionFile, timeout=timeout):
        if answer.reply is None:
            log.warning("mission/file answered with an error: %s", answer.error)
            continue
        try:
            return load_mission_text(answer.reply.text, source=answer.reply.path or answer.reply.name)
        except InputError as exc:
            log.warning("the mission served on mission/file does not load: %s", exc)
    return None


def fetch_status(session: zenoh.Session, timeout: float = MISSION_QUERY_TIMEOUT_S) -> StatusReport | None:
    """The sequencer's answer on gs/cmd/status (phase, drones alive), or None when nobody answers."""
    return next((a.reply for a in call(session, keys.CMD_STATUS, None, StatusReport, timeout=timeout)
                 if a.reply is not None), None)


class Dashboard:
    """A running dashboard: a bus session (its own, or one handed in), a recording stream and its outputs,
    and the Recorder that logs. start() / stop(), or use it as a context manager.

    mission: a Mission, a mission file path, or None (then it is fetched from mission/file).
    record / web / connect / grpc_port / web_port: see viewer.open_outputs. capacity: frames queued before
    the oldest are dropped. say: where the operator's hints go (print by default).
    """

    def __init__(self, bus: BusOptions | zenoh.Session = BusOptions(), *, mission: Mission | str | Path | None = None,
                 record: str | Path | None = None, web: bool = False, connect: str | None = None,
                 grpc_port: int = DEFAULT_GRPC_PORT, web_port: int = DEFAULT_WEB_PORT, capacity: int = 4096,
                 say: Callable[[str], None] = print) -> None:
        self.bus = bus
        self.mission = load_mission(mission) if isinstance(mission, (str, Path)) else mission
        self.record = Path(record) if record is not None else None
        self.web, self.connect = web, connect
        self.grpc_port, self.web_port = grpc_port, web_port
        self.capacity = capacity
        self.say = say
        self.session: zenoh.Session | None = None
        self.rec: rr.RecordingStream | None = None
        self.outputs: Outputs | None = None
        self.recorder: Recorder | None = None
        self._token: zenoh.LivelinessToken | None = None
        self._own_session = False
        self.logged: dict[str, int] = {}   # payloads logged per kind, and frames dropped, once stopped
        self.dropped = 0

    def start(self) -> Dashboard:
        if isinstance(self.bus, BusOptions):
            self.session = self.bus.open()
            self._own_session = True
        else:
            self.session = self.bus
        try:
            self._start_recording()
        except BaseException:
            self.stop()
            raise
        return self

    def _start_recording(self) -> None:
        assert self.session is not None
        session = self.session
        if self.mission is None:  # already running: name the recording after it (else it comes with the sequencer)
            self.mission = fetch_mission(session)
        name = self.mission.name if self.mission is not None else "dashboard"
        self.rec = rr.RecordingStream(APPLICATION_ID, make_default=False, make_thread_default=False)
        self.outputs = open_outputs(self.rec, build_blueprint(DrawSettings.from_mission(self.mission)),
                                    record=self.record, web=self.web, connect=self.connect, grpc_port=self.grpc_port,
                                    web_port=self.web_port, name=name, say=self.say)
        self.rec.send_recording_name(name)
        self.recorder = Recorder(self.rec, mission=self.mission, capacity=self.capacity,
                                 fetch_mission=lambda: fetch_mission(session),
                                 fetch_status=lambda: fetch_status(session))
        self.recorder.attach(session)
        self.recorder.start()
        # after the subscriptions: whoever waits for the token (gs launch's sim) then loses no payload
        self._token = session.liveliness().declare_token(keys.process_alive(PROCESS_NAME))

    def stop(self) -> None:
        """Unsubscribe, log what is queued, close the recording (the .rrd is complete after this), stop servers."""
        if self._token is not None:
            self._token.undeclare()
            self._token = None
        if self.recorder is not None:
            self.recorder.detach()
            self.recorder.stop()
            self.logged, self.dropped = dict(self.recorder.logged), self.recorder.queue.dropped
            if self.dropped:
                self.say(f"the dashboard dropped {self.dropped} frames under load (see log/dashboard)")
            self.recorder = None
        if self.rec is not None:
            self.rec.flush(timeout_sec=2.0)
            self.rec.disconnect()  # finalises the file sink: footer written, file complete
            self.rec = None
        if self.outputs is not None:
            self.outputs.stop()
            self.outputs = None
        if self._own_session and self.session is not None:
            close_quietly(self.session)
        self.session = None

    def __enter__(self) -> Dashboard:
        return self.start()

    def __exit__(self, *exc: object) -> None:
        self.stop()


def run_dashboard(bus: BusOptions | zenoh.Session = BusOptions(), *, mission: Mission | str | Path | None = None,
                  record: str | Path | None = None, web: bool = False, connect: str | None = None,
                  grpc_port: int = DEFAULT_GRPC_PORT, web_port: int = DEFAULT_WEB_PORT, capacity: int = 4096,
                  stop: threading.Event | None = None, say: Callable[[str], None] = print) -> Dashboard:
    """Run a dashboard until `stop` is set (or, on the main thread, SIGINT / SIGTERM); returns it stopped.

    This is the process entry of `gs dashboard` and what `gs launch` (without --headless) starts.
    It keeps torch to one thread so that it never competes with the planners for cores.
    """
    torch.set_num_threads(1)
    stop = stop or threading.Event()
    previous = {}
    if threading.current_thread() is threading.main_thread():
        for sig in (signal.SIGINT, signal.SIGTERM):
            previous[sig] = signal.signal(sig, lambda *_: stop.set())
    dashboard = Dashboard(bus, mission=mission, record=record, web=web, connect=connect, grpc_port=grpc_port,
                          web_port=web_port, capacity=capacity, say=say)
    try:
        dashboard.start()
        say("dashboard running; Ctrl-C to detach (the mission goes on)")
        while not stop.wait(0.5):  # a timed wait, so that a signal handler runs promptly
            pass
    finally:
        dashboard.stop()
        for sig, handler in previous.items():
            signal.signal(sig, handler)
    return dashboard
