"""`gs dashboard --web` on loopback, rendered by headless Chromium: the page shows the recording."""

from __future__ import annotations

import signal
import subprocess
import sys
from pathlib import Path

import pytest

from dashboard_synthetic import TEST_MISSION_YAML, publish, synthetic_run, wait_until_matched
from groundstation.bus import keys
from groundstation.bus.session import close_quietly, free_tcp_port, open_session
from groundstation.dashboard import scene
from groundstation.dashboard.browser import find_chromium
from groundstation.dashboard.screenshot import colour_fraction, screenshot_url
from groundstation.dashboard.urls import web_viewer_url
from groundstation.dashboard.viewer import free_ports
from groundstation.mission import load_mission_text

pytestmark = [
    pytest.mark.e2e,
    pytest.mark.skipif(find_chromium() is None, reason="Chromium is not installed (apt-get install chromium; "
                                                       ".ci/run does it): the web viewer cannot be rendered"),
]
GS = str(Path(sys.executable).with_name("gs"))


def listening_addresses(port: int) -> set[str]:
    """Local IPv4 addresses with a TCP socket listening on `port` (from /proc/net/tcp)."""
    found = set()
    for line in Path("/proc/net/tcp").read_text().splitlines()[1:]:
        local, state = line.split()[1], line.split()[3]
        address, hex_port = local.split(":")
        if state == "0A" and int(hex_port, 16) == port:  # 0A: LISTEN
            found.add(".".join(str(int(address[i:i + 2], 16)) for i in (6, 4, 2, 0)))
    return found


def drawn(png: bytes) -> bool:
    """The recording is on screen: flying drones (green) and the pattern's outline (blue) are drawn."""
    return (colour_fraction(png, scene.STATE_COLOURS["flying"], tolerance=30) > 5e-4
            and colour_fraction(png, scene.PATTERN_COLOUR, tolerance=30) > 5e-4)


def test_web_viewer_on_loopback_shows_the_live_recording(tmp_path):
    mission_file = tmp_path / "dashtest.yaml"
    mission_file.write_text(TEST_MISSION_YAML)
    run = synthetic_run(load_mission_text(TEST_MISSION_YAML), ticks=15, phase_ticks=(0,))
    bus_port = free_tcp_port()
    grpc_port, web_port = free_ports(2)
    hub = open_session(listen=[f"tcp/127.0.0.1:{bus_port}"])
    proc = subprocess.Popen([GS, "dashboard", "--web", "--grpc-port", str(grpc_port), "--web-port", str(web_port),
                             "--mission", str(mission_file), "--connect", f"tcp/127.0.0.1:{bus_port}"],
                            stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
    try:
        wait_until_matched(hub, [keys.state("cf1"), keys.MISSION_PATTERN, keys.MISSION_PHASE], timeout=40)
        assert listening_addresses(grpc_port) == {"127.0.0.1"} and listening_addresses(web_port) == {"127.0.0.1"}
        publish(hub, run.messages)
        shot = screenshot_url(web_viewer_url(web_port, grpc_port), tmp_path / "web.png", width=1000, height=700,
                              timeout_s=45, poll_s=1.0, ready=drawn)
        proc.send_signal(signal.SIGINT)
        out, _ = proc.communicate(timeout=30)
    finally:
        close_quietly(hub)
        if proc.poll() is None:
            proc.kill()
            proc.communicate()
    assert proc.returncode == 0, out
    assert web_viewer_url(web_port, grpc_port) in out
    assert shot.title == "Rerun Viewer"
    # a blank page, the loading screen or rerun's welcome screen has neither colour
    assert shot.settled and drawn(shot.path.read_bytes()), f"viewer did not show the recording; console: {shot.console[:5]}"
    assert listening_addresses(web_port) == set()  # the web server went with the dashboard
