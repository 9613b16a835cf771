"""The cflib-backed radio driver: lazy optional import, URI errors, broadcast fan-out, link errors, and a real
cflib UDP link to a virtual Crazyflie."""

from __future__ import annotations

import math
import subprocess
import sys

import pytest

pytest.importorskip("cflib")

import cflib.crtp  # noqa: E402

from drivers.cflib_radio import CflibRadioDriver  # noqa: E402
from drivers.crtp import CrtpPacket, EmergencyStop, PositionSetpoint, StopSetpoint, Takeoff  # noqa: E402
from drivers.link import LinkError  # noqa: E402
from groundstation.errors import InputError  # noqa: E402
from sim_backend.crazyflie import VirtualCrazyflie  # noqa: E402
from sim_backend.realtime import RealTimeLoop  # noqa: E402
from sim_backend.udp_link import CrtpUdpServer  # noqa: E402
from sim_backend.world import World  # noqa: E402


def test_without_cflib_the_driver_says_how_to_install_it():
    code = (
        "import sys; sys.modules['cflib'] = None\n"
        "import drivers.cflib_radio as m\n"  # importing the module must not need cflib
        "from groundstation.errors import InputError\n"
        "try:\n    m.CflibRadioDriver()\nexcept InputError as e:\n    print('ERR', e)\n"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=60)
    assert out.returncode == 0, out.stderr
    assert 'ERR drivers.radio: the real-radio driver needs cflib, an optional extra: pip install -e ".[radio]"' in out.stdout


def test_bad_and_unreachable_uris():
    driver = CflibRadioDriver()
    with pytest.raises(InputError, match="radio:// or udp://"):
        driver.connect("usb://0")
    with pytest.raises(InputError, match="channel must be an integer"):
        driver.connect("radio://0/999/2M/E7E7E7E701")
    with pytest.raises(LinkError, match="cflib could not open radio://0/80/2M/E7E7E7E701"):
        driver.connect("radio://0/80/2M/E7E7E7E701")  # no Crazyradio on this machine


class _FakeCflibLinkDriver:
    """Stands in for cflib's RadioDriver (no dongle here): records what the link would transmit."""

    def __init__(self, uri, link_error_callback) -> None:
        self.uri = uri
        self.error = link_error_callback
        self.sent: list[bytes] = []

    def send_packet(self, pk) -> bool:
        self.sent.append(bytes([pk.header]) + bytes(pk.data))
        return True

    def close(self) -> None:
        pass


def test_broadcast_is_one_unicast_per_open_link_on_the_channel(monkeypatch):
    fakes: dict[str, _FakeCflibLinkDriver] = {}

    def fake_get_link_driver(uri, radio_link_statistics_callback=None, link_error_callback=None):
        fakes[uri] = _FakeCflibLinkDriver(uri, link_error_callback)
        return fakes[uri]

    monkeypatch.setattr(cflib.crtp, "get_link_driver", fake_get_link_driver)
    driver = CflibRadioDriver()
    a = driver.connect("radio://0/80/2M/E7E7E7E701")
    driver.connect("radio://0/80/2M/E7E7E7E702")
    driver.connect("radio://0/90/2M/E7E7E7E703")
    broadcast = driver.connect("radio://0/80/2M/FFE7E7E7E7")
    assert broadcast.send(Takeoff(1.0, 2.0).encode())
    wire = Takeoff(1.0, 2.0).encode().to_bytes()
    assert {uri: f.sent for uri, f in fakes.items()} == {
        "radio://0/80/2M/E7E7E7E701": [wire],
        "radio://0/80/2M/E7E7E7E702": [wire],
        "radio://0/90/2M/E7E7E7E703": [],
    }
    fakes["radio://0/80/2M/E7E7E7E701"].error("Too many packets lost")
    assert a.send(StopSetpoint().encode()) is False
    stats = a.stats()
    assert (stats.sent, stats.dropped, stats.errors, stats.last_error) == (1, 1, 1, "Too many packets lost")
    with pytest.raises(LinkError, match="already open"):
        driver.connect("radio://0/80/2M/E7E7E7E702")
    driver.close()


def test_cflib_udp_link_flies_a_virtual_crazyflie_and_stops_it():
    world = World()
    cf = world.add_crazyflie(VirtualCrazyflie("cf1", (0.0, 0.0, 0.0), uri="radio://0/80/2M/E7E7E7E701"))
    with CrtpUdpServer() as server, RealTimeLoop(world) as loop, CflibRadioDriver() as driver:
        port = server.add(cf, port=0)
        server.start()
        link = driver.connect(f"udp://127.0.0.1:{port}")
        assert link.send(Takeoff(0.6, 1.0).encode())
        assert loop.wait_until(lambda w: cf.status == "hovering", timeout=10.0)
        assert cf.position[2] == pytest.approx(0.6, abs=0.05)
        target = (0.4, -0.3, 0.8)
        reached = False
        for _ in range(200):  # stream at up to 20 Hz until the drone is there
            link.send(PositionSetpoint(*target).encode())
            if loop.wait_until(lambda w: math.dist(cf.position, target) < 0.03, timeout=0.05):
                reached = True
                break
        assert reached and cf.status == "streaming"
        link.send(CrtpPacket(7, 0, b"\x07\x01"))  # a malformed setpoint over UDP is rejected, not flown
        link.send(EmergencyStop().encode())
        assert loop.wait_until(lambda w: cf.status == "emergency" and cf.position[2] == 0.0, timeout=10.0)
        assert cf.rejected["length"] == 1
        assert link.stats().sent == server.datagrams["cf1"]
