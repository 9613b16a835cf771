"""Where the dashboard's recording goes: an .rrd file, rerun's web viewer served on loopback, a running
viewer, or a native viewer it starts; with no display and nothing asked, an .rrd it names.

The viewer and the web server are the `rerun` binary shipped inside the rerun-sdk wheel
(site-packages/rerun_cli/rerun), started directly (the bin/rerun wrapper would survive a kill) and
always bound to 127.0.0.1: `--serve-web --bind 127.0.0.1 --port GRPC --web-viewer-port WEB`.
"""

from __future__ import annotations

import os
import socket
import subprocess
import sys
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from datetime import datetime
from pathlib import Path

import rerun as rr
import rerun.blueprint as rrb

from groundstation.dashboard.urls import (DEFAULT_GRPC_PORT, DEFAULT_WEB_PORT, LOOPBACK, check_viewer_url, proxy_url,
                                         web_viewer_url)
from groundstation.errors import InputError
from groundstation.output_paths import writable_file

START_TIMEOUT_S = 30.0


def rerun_binary() -> Path:
    """The rerun viewer / server binary: $RERUN_CLI_PATH, else the one inside the rerun-sdk wheel."""
    override = os.environ.get("RERUN_CLI_PATH")
    if override:
        return Path(override)
    import rerun_cli

    path = Path(rerun_cli.__file__).parent / ("rerun.exe" if sys.platform.startswith("win") else "rerun")
    if not path.is_file():
        raise InputError(f"the rerun binary is missing from the rerun-sdk install (looked for {path})", where="rerun")
    return path


def has_display() -> bool:
    """Whether a native viewer window can open: always on macOS / Windows, with DISPLAY or WAYLAND_DISPLAY on Linux."""
    if sys.platform == "darwin" or sys.platform.startswith("win"):
        return True
    return bool(os.environ.get("DISPLAY") or os.environ.get("WAYLAND_DISPLAY"))


def default_recording_path(name: str, directory: Path = Path("results/dashboard")) -> Path:
    """results/dashboard/<name>-<YYYYmmdd-HHMMSS>.rrd (results/ is where this project's outputs go)."""
    return directory / f"{name}-{datetime.now().strftime('%Y%m%d-%H%M%S')}.rrd"


def how_to_open(recording: Path) -> str:
    """The operator's next step for an .rrd, with or without a display."""
    return f"open it with: rerun {recording}  (no display: gs dashboard serve {recording}, then open the URL it prints)"


def free_ports(count: int = 1) -> list[int]:
    """`count` distinct TCP ports on 127.0.0.1 that are free now (held open together, so they differ)."""
    sockets = [socket.socket(socket.AF_INET, socket.SOCK_STREAM) for _ in range(count)]
    try:
        for s in sockets:
            s.bind((LOOPBACK, 0))
        return [int(s.getsockname()[1]) for s in sockets]
    finally:
        for s in sockets:
            s.close()


def _port_taken(port: int) -> bool:
    with socket.socket(socket.AF_INET, socket.SOCK_STREAM) as s:
        s.settimeout(0.2)
        return s.connect_ex((LOOPBACK, port)) == 0


class RerunProcess:
    """A running rerun binary (web server or native viewer) that this process started."""

    def __init__(self, args: Sequence[str], *, detach: bool = False) -> None:
        self.args = [str(a) for a in args]
        self.stderr_path = None if detach else _log_file()
        self._stderr = None if detach else open(self.stderr_path, "wb")  # noqa: SIM115 (closed in stop)
        self.process = subprocess.Popen(self.args, stdin=subprocess.DEVNULL, stdout=subprocess.DEVNULL,
                                        stderr=self._stderr or subprocess.DEVNULL, start_new_session=True)

    def wait_listening(self, ports: Sequence[int], timeout: float = START_TIMEOUT_S) -> None:
        """Return once every port accepts connections; InputError with the binary's output if it exits first."""
        deadline = time.monotonic() + timeout
        pending = list(ports)
        while pending:
            if self.process.poll() is not None:
                raise InputError(f"rerun exited with code {self.process.returncode}: {self.output_tail()}", where="rerun")
            if time.monotonic() > deadline:
                self.stop()
                raise InputError(f"rerun did not listen on {pending} within {timeout:.0f} s", where="rerun")
            pending = [p for p in pending if not _port_taken(p)]
            if pending:
                time.sleep(0.05)  # polling a port that is coming up

    def output_tail(self, chars: int = 600) -> str:
        if self.stderr_path is None or not Path(self.stderr_path).exists():
            return ""
        return Path(self.stderr_path).read_bytes()[-chars:].decode(errors="replace").strip()

    def stop(self, timeout: float = 5.0) -> None:
        if self.process.poll() is None:
            self.process.terminate()
            try:
                self.process.wait(timeout)
            except subprocess.TimeoutExpired:
                self.process.kill()
                self.process.wait(timeout)
        if self._stderr is not None:
            self._stderr.close()
            self._stderr = None
            Path(self.stderr_path).unlink(missing_ok=True)


def _log_file() -> str:
    import tempfile

    fd, path = tempfile.mkstemp(prefix="gs-rerun-", suffix=".log")
    os.close(fd)
    return path


def serve_web(*, grpc_port: int = DEFAULT_GRPC_PORT, web_port: int = DEFAULT_WEB_PORT,
              recordings: Sequence[Path] = ()) -> RerunProcess:
    """Start rerun's web viewer server on 127.0.0.1 (gRPC proxy on grpc_port, page on web_port), serving
    `recordings` (.rrd files) or whatever an SDK streams to proxy_url(grpc_port)."""
    for port, where in ((grpc_port, "--grpc-port"), (web_port, "--web-port")):
        if _port_taken(port):
            raise InputError(f"port {port} on {LOOPBACK} is already in use (another viewer?); pick another", where=where)
    server = RerunProcess([rerun_binary(), "--serve-web", "--bind", LOOPBACK, "--port", grpc_port,
                           "--web-viewer-port", web_port, *[str(p) for p in recordings]])
    server.wait_listening([grpc_port, web_port])
    return server


def spawn_native_viewer(grpc_port: int) -> RerunProcess:
    """Open a native viewer window listening on 127.0.0.1:grpc_port; it stays open after the dashboard exits."""
    viewer = RerunProcess([rerun_binary(), "--bind", LOOPBACK, "--port", grpc_port, "--expect-data-soon"], detach=True)
    viewer.wait_listening([grpc_port])
    return viewer


@dataclass
class Outputs:
    """What open_outputs set up: sink descriptions for the operator, and servers to stop at the end."""

    recording: Path | None = None
    web_url: str | None = None
    viewer_url: str | None = None
    servers: list[RerunProcess] = field(default_factory=list)

    def stop(self) -> None:
        for server in self.servers:
            server.stop()
        self.servers.clear()


def open_outputs(rec: rr.RecordingStream, blueprint: rrb.Blueprint, *, record: Path | None = None,
                 web: bool = False, connect: str | None = None, grpc_port: int = DEFAULT_GRPC_PORT,
                 web_port: int = DEFAULT_WEB_PORT, name: str = "dashboard",
                 say: Callable[[str], None] = print) -> Outputs:
    """Point `rec` at every output asked for (several at once are fine) and tell the operator how to open them.

    record: write an .rrd; web: serve rerun's web viewer on loopback; connect: stream to a running viewer.
    None of them: a native viewer window if there is a display, else an .rrd at default_recording_path(name).
    """
    out = Outputs()
    sinks: list[rr.FileSink | rr.GrpcSink] = []
    if connect is not None:
        out.viewer_url = check_viewer_url(connect)
        sinks.append(rr.GrpcSink(out.viewer_url))
    if web:
        out.servers.append(serve_web(grpc_port=grpc_port, web_port=web_port))
        out.web_url = web_viewer_url(web_port, grpc_port)
        sinks.append(rr.GrpcSink(proxy_url(grpc_port)))
    if record is None and not sinks:
        if has_display():
            (port,) = free_ports(1)
            spawn_native_viewer(port)
            out.viewer_url = proxy_url(port)
            sinks.append(rr.GrpcSink(out.viewer_url))
        else:
            record = default_recording_path(name)
            say("no display (DISPLAY is unset): recording to a file instead of opening a viewer")
    if record is not None:
        record = writable_file(record, "--record")
        record.parent.mkdir(parents=True, exist_ok=True)
        out.recording = record
        sinks.append(rr.FileSink(record))
    rec.set_sinks(*sinks, default_blueprint=blueprint)
    if out.recording is not None:
        say(f"recording to {out.recording}; {how_to_open(out.recording)}")
    if out.web_url is not None:
        say(f"web viewer (this machine only): {out.web_url}")
    if connect is not None:
        say(f"streaming to the viewer at {out.viewer_url}")
    return out
