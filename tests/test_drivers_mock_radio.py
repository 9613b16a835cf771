"""The mocked Crazyradio on a manual clock: addressing, broadcast, sim-clock delivery, loss, latency, budget,
the air between processes, URIs."""

from __future__ import annotations

import pytest

from drivers.crtp import PositionSetpoint, StopSetpoint, decode
from drivers.mock_radio import AirBurst, AirPacket, LinkConditions, MockRadioConfig, MockRadioDriver, RadioMedium
from drivers.uri import parse_link_uri, parse_radio_uri, parse_udp_uri
from groundstation.bus.codec import PayloadError
from groundstation.errors import InputError


class Clock:
    def __init__(self) -> None:
        self.t = 0.0

    def __call__(self) -> float:
        return self.t


def _air(config: MockRadioConfig | None = None, drones: dict[str, str] | None = None):
    clock = Clock()
    medium = RadioMedium(clock, config)
    inbox: dict[str, list[bytes]] = {}
    for name, uri in (drones or {}).items():
        inbox[name] = []
        medium.register(uri, inbox[name].append)
    return clock, medium, MockRadioDriver(medium), inbox


def test_delivery_waits_for_sim_time_to_pass_the_arrival_time():
    cfg = MockRadioConfig(LinkConditions(latency_s=0.010))
    clock, medium, driver, inbox = _air(cfg, {"cf1": "radio://0/80/2M/E7E7E7E701"})
    link = driver.connect("radio://0/80/2M/E7E7E7E701")
    assert link.send(PositionSetpoint(1, 2, 3).encode())
    airtime = 1 / 1000
    medium.deliver_due(0.010)  # transmission takes 1 ms of air time first
    assert inbox["cf1"] == []
    medium.deliver_due(0.010 + airtime)
    assert inbox["cf1"] == [PositionSetpoint(1, 2, 3).encode().to_bytes()]
    stats = link.stats()
    assert (stats.sent, stats.delivered, stats.lost) == (1, 1, 0)
    assert stats.latency_mean_s == pytest.approx(0.011)


def test_unicast_reaches_only_its_address():
    drones = {"cf1": "radio://0/80/2M/E7E7E7E701", "cf2": "radio://0/80/2M/E7E7E7E702"}
    clock, medium, driver, inbox = _air(None, drones)
    driver.connect("radio://0/80/2M/E7E7E7E702").send(StopSetpoint().encode())
    medium.deliver_due(1.0)
    assert (len(inbox["cf1"]), len(inbox["cf2"])) == (0, 1)


def test_broadcast_reaches_every_drone_on_the_channel_and_none_on_another():
    drones = {
        "cf1": "radio://0/80/2M/E7E7E7E701",
        "cf2": "radio://0/80/2M/E7E7E7E702",
        "cf3": "radio://0/90/2M/E7E7E7E703",
        "cf4": "radio://0/80/1M/E7E7E7E704",
    }
    clock, medium, driver, inbox = _air(None, drones)
    link = driver.connect("radio://0/80/2M/FFE7E7E7E7")
    link.send(StopSetpoint().encode())
    medium.deliver_due(1.0)
    assert {n: len(v) for n, v in inbox.items()} == {"cf1": 1, "cf2": 1, "cf3": 0, "cf4": 0}
    assert link.stats().delivered == 2  # one delivery per drone reached


def test_a_unicast_to_nobody_is_counted_lost():
    clock, medium, driver, inbox = _air(None, {"cf1": "radio://0/80/2M/E7E7E7E701"})
    link = driver.connect("radio://0/80/2M/E7E7E7E799")
    link.send(StopSetpoint().encode())
    medium.deliver_due(1.0)
    assert (link.stats().sent, link.stats().lost, link.stats().delivered) == (1, 1, 0)


def test_configured_loss_shows_in_statistics_and_is_seeded():
    def run(seed: int):
        cfg = MockRadioConfig(LinkConditions(loss=0.2), seed=seed)
        clock, medium, driver, inbox = _air(cfg, {"cf1": "radio://0/80/2M/E7E7E7E701"})
        link = driver.connect("radio://0/80/2M/E7E7E7E701")
        for k in range(2000):
            clock.t = k * 0.01
            link.send(StopSetpoint().encode())
            medium.deliver_due(clock.t)
        medium.deliver_due(100.0)
        return link.stats(), len(inbox["cf1"])

    stats, received = run(seed=1)
    assert stats.loss_rate == pytest.approx(0.2, abs=0.03)
    assert stats.delivered == received and stats.lost + stats.delivered == 2000
    assert run(seed=1)[0] == stats  # same seed, same losses
    assert run(seed=2)[0].lost != stats.lost


def test_jitter_spreads_latency_but_never_reorders_a_link():
    cfg = MockRadioConfig(LinkConditions(latency_s=0.004, jitter_s=0.002), seed=5)
    clock, medium, driver, inbox = _air(cfg, {"cf1": "radio://0/80/2M/E7E7E7E701"})
    link = driver.connect("radio://0/80/2M/E7E7E7E701")
    for k in range(500):
        clock.t = k * 0.01
        link.send(PositionSetpoint(float(k), 0, 0).encode())
        medium.deliver_due(clock.t)
    medium.deliver_due(100.0)
    xs = [decode(raw).x for raw in inbox["cf1"]]
    assert xs == sorted(xs) and len(xs) == 500
    stats = link.stats()
    assert stats.latency_mean_s == pytest.approx(0.005, abs=0.0005)  # 1 ms air time + 4 ms latency
    assert stats.latency_max_s > 0.008


def test_conditions_can_differ_per_drone():
    drones = {"cf1": "radio://0/80/2M/E7E7E7E701", "cf2": "radio://0/80/2M/E7E7E7E702"}
    clock, medium, driver, inbox = _air(MockRadioConfig(seed=3), drones)
    medium.set_conditions(0xE7E7E7E702, LinkConditions(loss=1.0))
    link = driver.connect("radio://0/80/2M/FFE7E7E7E7")
    for _ in range(10):
        link.send(StopSetpoint().encode())
    medium.deliver_due(1.0)
    assert (len(inbox["cf1"]), len(inbox["cf2"])) == (10, 0)


def test_packet_budget_per_dongle_queues_then_drops():
    cfg = MockRadioConfig(LinkConditions(latency_s=0.0), max_queue_s=0.05)
    drones = {f"cf{i}": f"radio://0/80/2M/E7E7E7E70{i}" for i in range(1, 5)}
    drones["far"] = "radio://1/80/2M/E7E7E7E709"
    clock, medium, driver, inbox = _air(cfg, drones)
    links = [driver.connect(f"radio://0/80/2M/E7E7E7E70{i}") for i in range(1, 5)]
    other_dongle = driver.connect("radio://1/80/2M/E7E7E7E709")
    # 4 drones x 100 packets at one instant: 1000 packets/s at 2M leaves room for ~51 ms of queue
    accepted = sum(link.send(StopSetpoint().encode()) for _ in range(100) for link in links)
    assert accepted == 51
    assert sum(link.stats().dropped for link in links) == 400 - 51
    assert other_dongle.send(StopSetpoint().encode())  # another dongle has its own budget
    medium.deliver_due(1.0)
    assert max(link.stats().latency_max_s for link in links) == pytest.approx(0.051, abs=1e-9)
    slow = MockRadioConfig(LinkConditions(latency_s=0.0))
    clock2, medium2, driver2, _ = _air(slow, {"cf1": "radio://0/80/250K/E7E7E7E701"})
    assert sum(driver2.connect("radio://0/80/250K/E7E7E7E701").send(StopSetpoint().encode()) for _ in range(100)) == 7


def test_closed_links_refuse_to_send():
    clock, medium, driver, inbox = _air(None, {"cf1": "radio://0/80/2M/E7E7E7E701"})
    link = driver.connect("radio://0/80/2M/E7E7E7E701")
    driver.close()
    assert link.send(StopSetpoint().encode()) is False


def test_two_drones_cannot_share_an_address():
    clock, medium, driver, inbox = _air(None, {"cf1": "radio://0/80/2M/E7E7E7E701"})
    with pytest.raises(InputError, match="share"):
        medium.register("radio://0/80/2M/E7E7E7E701", lambda raw: None)
    with pytest.raises(InputError, match="broadcast"):
        medium.register("radio://0/80/2M/FFE7E7E7E7", lambda raw: None)


def test_radio_uris_parse_like_cflib():
    uri = parse_radio_uri("radio://0/80/2M/E7E7E7E701")
    assert (uri.dongle, uri.channel, uri.datarate, uri.address, uri.drone_id) == (0, 80, "2M", 0xE7E7E7E701, 1)
    assert str(uri) == "radio://0/80/2M/E7E7E7E701"
    assert parse_radio_uri("radio://0").channel == 2 and parse_radio_uri("radio://0").address == 0xE7E7E7E7E7
    assert parse_radio_uri("radio://1/10/250K/E7").address == 0xE7  # cflib pads short addresses with zeros
    assert parse_radio_uri("radio://0/80/2M/FFE7E7E7E7").is_broadcast
    assert parse_udp_uri("udp://127.0.0.1:19851").port == 19851
    assert parse_link_uri("udp://localhost:19850").host == "localhost"


@pytest.mark.parametrize(
    ("uri", "words"),
    [
        ("radio://0/200/2M/E7E7E7E701", "channel must be an integer 0-125"),
        ("radio://0/80/3M/E7E7E7E701", "data rate must be one of 250K, 1M, 2M"),
        ("radio://0/80/2M/E7E7E7E7ZZ", "address must be up to 10 hex digits"),
        ("radio://0/80/2M/E7E7E7E7010", "address must be up to 10 hex digits"),
        ("radio://abc/80/2M/E7E7E7E701", "dongle must be a number"),
        ("radio://0/80/2M/E7E7E7E701/9", "too many path parts"),
        ("usb://0", "expected a radio URI"),
        ("udp://127.0.0.1", "expected udp://HOST:PORT"),
        ("udp://127.0.0.1:99999", "expected udp://HOST:PORT"),
        ("radio://[0/80/2M/E7", "Invalid IPv6 URL"),  # urllib's ValueError came out of connect
        ("udp://[::1:19850", "Invalid IPv6 URL"),
    ],
)
def test_bad_uris_give_clear_errors(uri, words):
    with pytest.raises(InputError, match=words) as err:
        MockRadioDriver(RadioMedium(Clock())).connect(uri) if uri.startswith(("radio", "usb")) else parse_udp_uri(uri)
    assert uri in str(err.value) or "expected a" in str(err.value)


def test_link_conditions_and_config_are_validated():
    with pytest.raises(InputError, match="radio.loss"):
        LinkConditions(loss=1.5)
    with pytest.raises(InputError, match="radio.latency_s"):
        LinkConditions(latency_s=-1)
    with pytest.raises(InputError, match="radio.packets_per_s.2M"):
        MockRadioConfig(packets_per_s={"2M": 0, "1M": 1, "250K": 1})


def test_air_packets_carry_remote_deliveries_between_two_media():
    """The radio manager's medium (drones registered remote) and the sim's medium (drones local), as in two
    processes joined by sim/air/<channel>: loss and arrival are decided once, on the radio side."""
    radio_clock, radio_air, radio_driver, _ = _air(MockRadioConfig(LinkConditions(latency_s=0.004)))
    for uri in ("radio://0/80/2M/E7E7E7E701", "radio://0/80/2M/E7E7E7E702"):
        radio_air.register_remote(uri)
    sim_clock, sim_air, _, inbox = _air(None, {"cf1": "radio://0/80/2M/E7E7E7E701", "cf2": "radio://0/80/2M/E7E7E7E702"})
    link = radio_driver.connect("radio://0/80/2M/FFE7E7E7E7")
    link.send(PositionSetpoint(1, 2, 3).encode())
    relayed = radio_air.take_relayed()
    assert [(p.channel, p.datarate, p.address) for p in relayed] == [(80, "2M", 0xE7E7E7E701), (80, "2M", 0xE7E7E7E702)]
    assert radio_air.take_relayed() == [] and link.stats().delivered == 2
    for packet in relayed:
        wire = packet.encode()
        assert AirPacket.decode(wire) == packet
        assert sim_air.inject(AirPacket.decode(wire))
    sim_air.deliver_due(0.004)
    assert inbox == {"cf1": [], "cf2": []}  # arrival is 1 ms air time + 4 ms latency after sending
    sim_air.deliver_due(0.005)
    assert inbox["cf1"] == inbox["cf2"] == [PositionSetpoint(1, 2, 3).encode().to_bytes()]
    assert not sim_air.inject(AirPacket(80, "2M", 0xE7E7E7E777, 0.0, b"\x7c\x00")) and sim_air.unroutable == 1


@pytest.mark.parametrize(
    ("wire", "words"),
    [
        (b"\x01\x50", "expected 20-50 bytes"),
        (b"\x02\x50\x02" + bytes(16) + b"\x7c\x00", "unsupported version 2"),
        (b"\x01\xff\x02" + bytes(16) + b"\x7c\x00", "out of range"),
        (b"\x01\x50\x07" + bytes(16) + b"\x7c\x00", "out of range"),
    ],
)
def test_malformed_air_packets_raise_payload_errors(wire, words):
    with pytest.raises(PayloadError, match=words):
        AirPacket.decode(wire)


def test_an_air_burst_carries_its_packets_in_order():
    packets = tuple(AirPacket(80, "2M", 0xE7E7E7E700 + i, 0.001 * i, bytes([0x7C, i]) * (i + 1)) for i in range(5))
    assert AirBurst.decode(AirBurst(packets).encode()) == AirBurst(packets)
    with pytest.raises(ValueError, match="1-255 packets"):
        AirBurst(()).encode()


@pytest.mark.parametrize(
    ("wire", "words"),
    [
        (b"\x01", "expected a version and a count"),
        (b"\x02\x01", "unsupported version 2"),
        (b"\x01\x00", "0 packets announced"),
        (b"\x01\x02" + bytes([21]) + AirPacket(80, "2M", 1, 0.0, b"\x7c\x00").encode(), "packets\\[1\\]: cut short"),
        (b"\x01\x01" + bytes([5]) + b"\x01\x50\x02\x00\x00", "packets\\[0\\]: AirPacket: expected 20-50 bytes"),
        (b"\x01\x01" + bytes([21]) + AirPacket(80, "2M", 1, 0.0, b"\x7c\x00").encode() + b"\x00", "1 bytes left over"),
        # an arrival the sim cannot turn into a physics step (it overflowed its integer step count)
        (b"\x01\x01" + bytes([21]) + AirPacket(80, "2M", 1, 1e308, b"\x7c\x00").encode(),
         "arrival 1e\\+308 out of range"),
        (b"\x01\x01" + bytes([21]) + AirPacket(80, "2M", 1, -1.0, b"\x7c\x00").encode(), "arrival -1.0 out of range"),
    ],
)
def test_malformed_air_bursts_raise_payload_errors_naming_the_packet(wire, words):
    with pytest.raises(PayloadError, match=words):
        AirBurst.decode(wire)


def test_a_dongle_can_have_its_own_budget_and_conditions():
    drones = {"cf1": "radio://0/80/2M/E7E7E7E701", "cf2": "radio://1/90/2M/E7E7E7E702"}
    clock, medium, driver, inbox = _air(MockRadioConfig(LinkConditions(latency_s=0.0), max_queue_s=0.05), drones)
    medium.set_dongle(1, packets_per_s=100.0, conditions=LinkConditions(loss=1.0))
    fast, slow = driver.connect(drones["cf1"]), driver.connect(drones["cf2"])
    assert sum(slow.send(StopSetpoint().encode()) for _ in range(20)) == 6  # 10 ms per packet, 50 ms of queue
    assert sum(fast.send(StopSetpoint().encode()) for _ in range(20)) == 20
    medium.deliver_due(1.0)
    assert (len(inbox["cf1"]), len(inbox["cf2"]), slow.stats().lost) == (20, 0, 6)
    with pytest.raises(InputError, match=r"radios\[1\].packets_per_s"):
        medium.set_dongle(1, packets_per_s=0)
