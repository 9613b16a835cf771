"""CRTP over UDP as cflib's own udp driver speaks it: cflib's HighLevelCommander and Commander, sending
through cflib.crtp's real UdpDriver, fly a virtual Crazyflie (the world runs in real time in a thread)."""

from __future__ import annotations

import math
import socket

import pytest

pytest.importorskip("cflib")

from cflib.crazyflie.commander import Commander  # noqa: E402
from cflib.crazyflie.high_level_commander import HighLevelCommander  # noqa: E402

from drivers.cflib_radio import import_cflib_crtp  # noqa: E402
from sim_backend.crazyflie import VirtualCrazyflie  # noqa: E402
from sim_backend.realtime import RealTimeLoop  # noqa: E402
from sim_backend.udp_link import CrtpUdpServer, default_udp_uri  # noqa: E402
from sim_backend.world import World  # noqa: E402


class _Platform:
    def get_protocol_version(self) -> int:
        return 12


class LinkBackedCrazyflie:
    """The two things cflib's commanders need from a Crazyflie: send_packet (to the real link driver) and platform."""

    def __init__(self, link_driver) -> None:
        self.platform = _Platform()
        self._link = link_driver

    def send_packet(self, pk) -> None:
        self._link.send_packet(pk)


def test_cflib_udp_driver_sends_takeoff_and_position_setpoints_and_the_drone_flies():
    world = World()
    cf = world.add_crazyflie(VirtualCrazyflie("cf1", (1.0, 1.0, 0.0), uri="radio://0/80/2M/E7E7E7E701"))
    with CrtpUdpServer() as server, RealTimeLoop(world) as loop:
        port = server.add(cf, port=0)
        server.start()
        crtp = import_cflib_crtp()
        link = crtp.get_link_driver(f"udp://127.0.0.1:{port}")
        assert type(link).__name__ == "UdpDriver"
        try:
            cflib_cf = LinkBackedCrazyflie(link)
            HighLevelCommander(cflib_cf).takeoff(0.5, 1.0)
            assert loop.wait_until(lambda w: cf.status == "hovering", timeout=10.0)
            assert cf.position == pytest.approx([1.0, 1.0, 0.5], abs=0.05)
            commander = Commander(cflib_cf)
            target = (1.5, 0.5, 1.0)
            reached = False
            for _ in range(200):
                commander.send_position_setpoint(*target, 0.0)
                if loop.wait_until(lambda w: math.dist(cf.position, target) < 0.03, timeout=0.05):
                    reached = True
                    break
            assert reached
            commander.send_notify_setpoint_stop()
            HighLevelCommander(cflib_cf).land(0.0, 1.0)
            assert loop.wait_until(lambda w: cf.status == "idle", timeout=10.0)
            assert cf.position[2] == 0.0 and sum(cf.rejected.values()) == 0
        finally:
            link.close()


def test_the_scan_probe_gets_an_answer_and_ports_follow_the_crazysim_convention():
    world = World()
    cfs = [world.add_crazyflie(VirtualCrazyflie(f"cf{i}", (i, 0.0, 0.0), uri=f"radio://0/80/2M/E7E7E7E70{i}")) for i in range(2)]
    assert default_udp_uri(0) == "udp://127.0.0.1:19850" and default_udp_uri(3) == "udp://127.0.0.1:19853"
    with CrtpUdpServer() as server:
        port = server.add(cfs[0], port=0)
        server.start()
        with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as probe:
            probe.settimeout(5.0)
            probe.sendto(b"\xff", ("127.0.0.1", port))  # what cflib's UdpDriver.scan_interface sends
            assert probe.recv(64) == b"\xff"
        assert server.uri_of("cf0") == f"udp://127.0.0.1:{port}"
    # default ports: base_port + index, taken in the order drones are added
    with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as s:
        s.bind(("127.0.0.1", 0))
        base = s.getsockname()[1]
    with CrtpUdpServer(base_port=base) as server:
        try:
            ports = [server.add(cf) for cf in cfs]
        except OSError:
            pytest.skip("base_port + 1 was taken by another process")
        assert ports == [base, base + 1]
        with pytest.raises(ValueError, match="already has a UDP endpoint"):
            server.add(cfs[0])
