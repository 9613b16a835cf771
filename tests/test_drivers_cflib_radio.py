"""The cflib-backed radio driver: lazy optional import, URI errors, broadcast fan-out, link errors, and a real
cflib UDP link to a virtual Crazyflie."""

from __future__ import annotations

import math
import subprocess
import sys
import threading

import pytest

pytest.importorskip("cflib")

import cflib.crtp  # noqa: E402

from drivers.cflib_radio import SEND_QUEUE, CflibRadioDriver  # noqa: E402
from drivers.crtp import (  # noqa: E402
    CrtpPacket,
    EmergencyStop,
    Land,
    NotifySetpointsStop,
    PackedPose,
    PositionSetpoint,
    StopSetpoint,
    Takeoff,
    pack_poses,
)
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
    """Stands in for cflib's RadioDriver (no dongle here): records what the link would transmit. While `hold`
    is clear, send_packet waits as cflib's does when the drone stops acknowledging (its queue stays full)."""

    def __init__(self, uri, link_error_callback) -> None:
        self.uri = uri
        self.error = link_error_callback
        self.sent: list[bytes] = []
        self.hold = threading.Event()
        self.hold.set()
        self.entered = threading.Event()  # send_packet was called
        self.raise_once: Exception | None = None
        self.inbox = [CrtpPacket(0, 0, b"console"), CrtpPacket(15, 3, b"")]  # what the drone sent back
        self.closed = False

    def send_packet(self, pk) -> bool:
        self.entered.set()
        self.hold.wait()
        if self.raise_once is not None:
            exc, self.raise_once = self.raise_once, None
            raise exc
        self.sent.append(bytes([pk.header]) + bytes(pk.data))
        return True

    def receive_packet(self, wait=0):
        return self.inbox.pop() if self.inbox else None

    def close(self) -> None:
        self.closed = True


@pytest.fixture
def fakes(monkeypatch) -> dict[str, _FakeCflibLinkDriver]:
    made: dict[str, _FakeCflibLinkDriver] = {}

    def fake_get_link_driver(uri, radio_link_statistics_callback=None, link_error_callback=None):
        made[uri] = _FakeCflibLinkDriver(uri, link_error_callback)
        return made[uri]

    monkeypatch.setattr(cflib.crtp, "get_link_driver", fake_get_link_driver)
    return made


def test_broadcast_is_one_unicast_per_open_link_on_the_channel(fakes):
    driver = CflibRadioDriver()
    a = driver.connect("radio://0/80/2M/E7E7E7E701")
    b = driver.connect("radio://0/80/2M/E7E7E7E702")
    c = driver.connect("radio://0/90/2M/E7E7E7E703")
    broadcast = driver.connect("radio://0/80/2M/FFE7E7E7E7")
    assert broadcast.send(Takeoff(1.0, 2.0).encode())
    assert all(link.flush(5.0) for link in (a, b, c))
    wire = Takeoff(1.0, 2.0).encode().to_bytes()
    assert {uri: f.sent for uri, f in fakes.items()} == {
        "radio://0/80/2M/E7E7E7E701": [wire],
        "radio://0/80/2M/E7E7E7E702": [wire],
        "radio://0/90/2M/E7E7E7E703": [],
    }
    assert [f.inbox for f in fakes.values()][:2] == [[], []]  # what the drones sent back is read, not kept
    with pytest.raises(LinkError, match="already open"):
        driver.connect("radio://0/80/2M/E7E7E7E702")
    driver.close()
    assert all(f.closed for f in fakes.values())
    assert a.send(StopSetpoint().encode()) is False


def test_a_packed_pose_goes_only_to_the_drones_it_holds_poses_for(fakes):
    driver = CflibRadioDriver()
    links = [driver.connect(f"radio://0/80/2M/E7E7E7E7{i:02X}") for i in (1, 2, 3)]
    broadcast = driver.connect("radio://0/80/2M/FFE7E7E7E7")
    poses = pack_poses([PackedPose(1, (0.0, 0.0, 1.0), (0.0, 0.0, 0.0, 1.0)),
                        PackedPose(3, (1.0, 0.0, 1.0), (0.0, 0.0, 0.0, 1.0))])
    assert len(poses) == 1 and broadcast.send(poses[0].encode())
    assert all(link.flush(5.0) for link in links)
    assert [len(f.sent) for f in fakes.values()] == [1, 0, 1]
    driver.close()


def test_a_drone_that_stops_acknowledging_holds_up_only_its_own_link(fakes):
    driver = CflibRadioDriver()
    fading = driver.connect("radio://0/80/2M/E7E7E7E701")
    other = driver.connect("radio://0/80/2M/E7E7E7E702")
    fake = fakes["radio://0/80/2M/E7E7E7E701"]
    fake.hold.clear()
    assert fading.send(Takeoff(1.0, 2.0).encode())
    assert fake.entered.wait(5.0)  # the link's thread now waits in cflib's send_packet
    commands = [fading.send(Land(0.0, 2.0).encode()) for _ in range(SEND_QUEUE + 1)]
    assert commands == [True] * SEND_QUEUE + [False]  # a full queue refuses, it does not block the caller
    assert other.send(EmergencyStop().encode()) and other.flush(5.0)
    assert fakes["radio://0/80/2M/E7E7E7E702"].sent == [EmergencyStop().encode().to_bytes()]
    fake.error("Too many packets lost")
    fake.hold.set()  # back in range: the queue drains, in order
    assert fading.flush(5.0)
    stats = fading.stats()
    assert (stats.sent, stats.dropped, stats.errors, stats.last_error) == (
        SEND_QUEUE + 1, 1, 1, "Too many packets lost")
    assert fading.send(StopSetpoint().encode())  # an error is reported, and the link goes on
    driver.close()
    assert fake.sent[-1] == StopSetpoint().encode().to_bytes()


def test_behind_a_stalled_link_only_the_newest_setpoint_and_pose_wait_and_a_command_drops_both(fakes):
    """A land must not wait behind a second of stale setpoints, nor be followed by one."""
    driver = CflibRadioDriver()
    link = driver.connect("radio://0/80/2M/E7E7E7E701")
    fake = fakes["radio://0/80/2M/E7E7E7E701"]
    fake.hold.clear()
    assert link.send(NotifySetpointsStop().encode()) and fake.entered.wait(5.0)
    for k in range(50):
        assert link.send(PositionSetpoint(0.01 * k, 0.0, 1.0).encode())
        assert link.send(pack_poses([PackedPose(1, (0.01 * k, 0.0, 1.0), (0.0, 0.0, 0.0, 1.0))])[0].encode())
    newest = PositionSetpoint(0.49, 0.0, 1.0).encode().to_bytes()
    fake.hold.set()
    assert link.flush(5.0)
    assert fake.sent[1:] == [newest, pack_poses([PackedPose(1, (0.49, 0.0, 1.0), (0.0, 0.0, 0.0, 1.0))])[0]
                             .encode().to_bytes()]
    fake.hold.clear()
    fake.entered.clear()
    assert link.send(StopSetpoint().encode()) and fake.entered.wait(5.0)
    assert link.send(PositionSetpoint(1.0, 0.0, 1.0).encode())
    assert link.send(Land(0.0, 2.0).encode())  # drops the queued setpoint: it would lift the drone again
    fake.hold.set()
    assert link.flush(5.0)
    assert fake.sent[-2:] == [StopSetpoint().encode().to_bytes(), Land(0.0, 2.0).encode().to_bytes()]
    assert link.stats().dropped == 0  # replaced stale traffic is not a refusal
    driver.close()


def test_a_link_whose_driver_raises_counts_the_error_and_goes_on(fakes):
    driver = CflibRadioDriver()
    link = driver.connect("radio://0/80/2M/E7E7E7E701")
    fake = fakes["radio://0/80/2M/E7E7E7E701"]
    fake.raise_once = OSError("USB transfer failed")
    assert link.send(Takeoff(1.0, 2.0).encode()) and link.flush(5.0)
    assert link.send(Land(0.0, 2.0).encode()) and link.flush(5.0)
    stats = link.stats()
    assert (stats.sent, stats.dropped, stats.errors, stats.last_error) == (1, 1, 1, "OSError: USB transfer failed")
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
        assert link.flush(5.0)  # (a command drops the setpoints still queued)
        link.send(EmergencyStop().encode())
        assert loop.wait_until(lambda w: cf.status == "emergency" and cf.position[2] == 0.0, timeout=10.0)
        assert cf.rejected["length"] == 1
        assert link.stats().sent == server.datagrams["cf1"]
