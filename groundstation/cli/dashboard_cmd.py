"""`gs dashboard`: the rerun live dashboard (docs/dashboard.md); `serve` and `screenshot` for recordings."""

from __future__ import annotations

import os
import signal
import threading
from pathlib import Path
from typing import Optional

import typer

from groundstation.dashboard.urls import DEFAULT_GRPC_PORT, DEFAULT_WEB_PORT, VIEWER_SCHEMES, web_viewer_url
from groundstation.errors import InputError
from groundstation.output_paths import writable_file_option

app = typer.Typer(help="Live rerun dashboard of a mission (it only subscribes: attach and detach at will).",
                  invoke_without_command=True)

DASHBOARD_NICENESS = 10  # the dashboard yields the CPU to planners on a shared machine


def split_connect(values: list[str]) -> tuple[tuple[str, ...], str | None]:
    """--connect values -> (zenoh endpoints, one rerun viewer URL or None); InputError for anything else."""
    endpoints, viewers = [], []
    for value in values:
        if value.startswith(VIEWER_SCHEMES):
            viewers.append(value)
        elif "/" in value and not value.startswith(("http://", "https://")):
            endpoints.append(value)
        else:
            raise InputError(f"expected a bus endpoint like tcp/127.0.0.1:7447 or a viewer URL like "
                             f"rerun+http://127.0.0.1:9876/proxy, found {value!r}", where="--connect")
    if len(viewers) > 1:
        raise InputError(f"give at most one viewer URL, found {len(viewers)}", where="--connect")
    return tuple(endpoints), (viewers[0] if viewers else None)


@app.callback()
def dashboard(
    ctx: typer.Context,
    mission: Optional[Path] = typer.Option(None, "--mission", "-m", metavar="FILE",
                                           help="mission file (default: fetched from the sequencer's mission/file "
                                                "queryable)"),
    record: Optional[Path] = typer.Option(None, "--record", metavar="PATH", help="write the recording to this .rrd"),
    web: bool = typer.Option(False, "--web", help="serve rerun's web viewer on 127.0.0.1 (and print its URL)"),
    connect: list[str] = typer.Option([], "--connect", metavar="ENDPOINT",
                                      help="a zenoh endpoint to join the bus (tcp/HOST:PORT), or a running viewer to "
                                           "stream to (rerun+http://HOST:PORT/proxy); repeatable"),
    listen: list[str] = typer.Option([], "--listen", metavar="ENDPOINT",
                                     help="zenoh endpoint to listen on (tcp/127.0.0.1:PORT)"),
    zenoh_config: Optional[Path] = typer.Option(None, "--zenoh-config", metavar="FILE",
                                                help="zenoh config file (JSON5)"),
    grpc_port: int = typer.Option(DEFAULT_GRPC_PORT, "--grpc-port", min=1, max=65535,
                                  help="with --web: the viewer's gRPC port"),
    web_port: int = typer.Option(DEFAULT_WEB_PORT, "--web-port", min=1, max=65535,
                                 help="with --web: the web page's port"),
    queue: int = typer.Option(4096, "--queue", min=1, help="frames queued before the oldest are dropped"),
) -> None:
    """Subscribe to the bus and log to rerun. With no --record/--web/--connect it opens a viewer window,
    or, with no display, records to results/dashboard/<mission>-<time>.rrd and says how to open it."""
    if ctx.invoked_subcommand is not None:
        return
    from groundstation.dashboard import BusOptions, run_dashboard

    endpoints, viewer = split_connect(connect)
    os.nice(DASHBOARD_NICENESS)
    run_dashboard(BusOptions(connect=endpoints, listen=tuple(listen), zenoh_config=zenoh_config), mission=mission,
                  record=record, web=web, connect=viewer, grpc_port=grpc_port, web_port=web_port, capacity=queue)


@app.command("serve")
def serve(
    recordings: list[Path] = typer.Argument(..., help=".rrd files to serve"),
    grpc_port: int = typer.Option(DEFAULT_GRPC_PORT, "--grpc-port", min=1, max=65535),
    web_port: int = typer.Option(DEFAULT_WEB_PORT, "--web-port", min=1, max=65535),
) -> None:
    """Serve recordings with rerun's web viewer on 127.0.0.1 (for a machine without a display: ssh -L)."""
    from groundstation.dashboard.viewer import serve_web

    for path in recordings:
        if not path.is_file():
            raise InputError(f"no such recording: {path}", where="RECORDINGS")
    server = serve_web(grpc_port=grpc_port, web_port=web_port, recordings=recordings)
    stop = threading.Event()
    for sig in (signal.SIGINT, signal.SIGTERM):
        signal.signal(sig, lambda *_: stop.set())
    typer.echo(f"web viewer (this machine only): {web_viewer_url(web_port, grpc_port)}   Ctrl-C to stop")
    try:
        while not stop.wait(0.5) and server.process.poll() is None:
            pass
    finally:
        server.stop()


@app.command("screenshot")
def screenshot(
    recording: Path = typer.Argument(..., help=".rrd to render"),
    out: Path = typer.Option(..., "--out", "-o", help="PNG to write", callback=writable_file_option),
    width: int = typer.Option(1400, "--width", min=200),
    height: int = typer.Option(900, "--height", min=200),
    timeout: float = typer.Option(90.0, "--timeout", min=1.0, help="seconds to wait for the viewer to settle"),
    until: Optional[float] = typer.Option(None, "--until", help="show the recording as it was at this sim_time (s) "
                                          "instead of at its end"),
) -> None:
    """Render a recording to a PNG with the real viewer: rerun's web viewer on loopback, headless Chromium."""
    from groundstation.dashboard.browser import BrowserError
    from groundstation.dashboard.screenshot import screenshot_recording

    if not recording.is_file():
        raise InputError(f"no such recording: {recording}", where="RECORDING")
    try:
        shot = screenshot_recording(recording, out, width=width, height=height, timeout_s=timeout, until_s=until)
    except BrowserError as exc:
        raise InputError(str(exc), where="chromium") from None
    state = "settled" if shot.settled else "did not settle; saved the last frame"
    typer.echo(f"wrote {shot.path} ({width}x{height}, viewer {state} after {shot.waited_s:.0f} s)")
