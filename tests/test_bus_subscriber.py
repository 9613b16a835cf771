"""The decoding subscriber, driven with hand-made samples: good ones reach the handler, bad ones are counted."""

from __future__ import annotations

import logging
from dataclasses import dataclass

import numpy as np
import zenoh

from groundstation.bus.payloads import ClockTick, DroneState
from groundstation.bus.subscriber import DecodingSubscriber, LatestSubscriber


@dataclass
class _Bytes:
    data: bytes

    def to_bytes(self) -> bytes:
        return self.data


@dataclass
class _Sample:  # the three attributes of zenoh.Sample the subscriber reads
    key_expr: str
    payload: _Bytes
    kind: zenoh.SampleKind


def _sample(key: str, data: bytes, kind=zenoh.SampleKind.PUT) -> _Sample:
    return _Sample(key, _Bytes(data), kind)


GOOD = ClockTick(tick=3, t_s=0.3, dt_s=0.1).encode()


def test_good_payloads_reach_the_handler_and_bad_ones_are_counted_per_key(caplog):
    got = []
    sub = DecodingSubscriber(ClockTick, lambda key, tick: got.append((key, tick.tick)))
    with caplog.at_level(logging.WARNING, logger="groundstation.bus"):
        sub(_sample("sim/clock", GOOD))
        for bad in (b"{", b'{"v": 9, "tick": 1, "t_s": 0, "dt_s": 0.1}', b'{"v": 1, "tick": "x", "t_s": 0, "dt_s": 0.1}'):
            sub(_sample("sim/clock", bad))
        sub(_sample("other/clock", b"not json"))
        sub(_sample("sim/clock", GOOD, kind=zenoh.SampleKind.DELETE))
    assert got == [("sim/clock", 3)]
    assert sub.counts() == {"received": {"sim/clock": 1}, "dropped": {"sim/clock": 3, "other/clock": 1},
                            "handler_errors": {}}
    warnings = [r for r in caplog.records if "dropping malformed" in r.getMessage()]
    assert len(warnings) == 2  # the first bad payload of each key, once
    assert "not JSON" in warnings[0].getMessage() and "sim/clock" in warnings[0].getMessage()


def test_an_exception_in_the_handler_never_escapes(caplog):
    def handler(key, payload):
        raise RuntimeError("boom")

    sub = DecodingSubscriber(ClockTick, handler)
    with caplog.at_level(logging.ERROR, logger="groundstation.bus"):
        sub(_sample("sim/clock", GOOD))
        sub(_sample("sim/clock", GOOD))
    assert sub.handler_errors == {"sim/clock": 2} and sub.received == {"sim/clock": 2}
    assert len([r for r in caplog.records if "failed" in r.getMessage()]) == 1


def test_a_payload_the_handler_refuses_is_dropped_and_logged_like_a_malformed_one(caplog):
    from groundstation.bus.codec import PayloadError

    def handler(key, tick):
        if tick.tick < 0:
            raise PayloadError(f"ClockTick.tick: expected a tick >= 0, found {tick.tick}")

    sub = DecodingSubscriber(ClockTick, handler)
    with caplog.at_level(logging.WARNING, logger="groundstation.bus"):
        for _ in range(2):
            sub(_sample("sim/clock", ClockTick(tick=-1, t_s=0.0, dt_s=0.1).encode()))
        sub(_sample("sim/clock", GOOD))
    assert sub.counts() == {"received": {"sim/clock": 3}, "dropped": {"sim/clock": 2}, "handler_errors": {}}
    (warning,) = [r.getMessage() for r in caplog.records]
    assert "dropping malformed ClockTick on sim/clock: ClockTick.tick: expected a tick >= 0" in warning


def test_a_broken_sample_object_is_caught_too():
    sub = DecodingSubscriber(DroneState, lambda key, state: None)
    sub(object())  # no key_expr, no payload: must not raise into zenoh's thread
    assert sub.handler_errors == {"?": 1}


def test_wait_for_returns_once_the_predicate_holds():
    sub = DecodingSubscriber(DroneState, lambda key, state: None)
    assert not sub.wait_for(lambda c: c["received"], timeout=0.01)
    state = DroneState(drone="cf1", stamp_s=0.0, frame_id=0, position=[0, 0, 0], velocity=[0, 0, 0],
                       covariance=np.eye(6), lost=False)
    sub(_sample("swarm/cf1/state", state.encode()))
    assert sub.wait_for(lambda c: c["received"].get("swarm/cf1/state") == 1, timeout=0.01)


def test_latest_keeps_the_newest_sample_per_key_and_decodes_only_what_is_asked_for(monkeypatch):
    arrivals, decoded = [], []
    real_decode = ClockTick.decode.__func__
    monkeypatch.setattr(ClockTick, "decode",
                        classmethod(lambda cls, data: decoded.append(data) or real_decode(cls, data)))
    sub = LatestSubscriber(ClockTick, arrivals.append)
    assert sub.latest() == {}
    for k in range(5):
        sub(_sample("sim/clock", ClockTick(tick=k, t_s=0.1 * k, dt_s=0.1).encode()))
    sub(_sample("other/clock", GOOD))
    assert arrivals == ["sim/clock"] * 5 + ["other/clock"] and decoded == []  # nothing decoded on arrival
    newest = sub.latest()
    assert {key: tick.tick for key, tick in newest.items()} == {"sim/clock": 4, "other/clock": 3}
    assert len(decoded) == 2  # the newest of each key, not the four it superseded
    assert sub.latest()["sim/clock"].tick == 4 and len(decoded) == 2  # nothing new: nothing decoded again
    assert sub.received == {"sim/clock": 5, "other/clock": 1}


def test_latest_of_wanted_keys_decodes_and_returns_only_those(monkeypatch):
    decoded = []
    real_decode = ClockTick.decode.__func__
    monkeypatch.setattr(ClockTick, "decode",
                        classmethod(lambda cls, data: decoded.append(data) or real_decode(cls, data)))
    sub = LatestSubscriber(ClockTick)
    sub(_sample("swarm/g/cf1/plan", GOOD))
    sub(_sample("swarm/g/cf2/plan", b"{"))  # malformed, on a key nobody wants: never decoded, never counted
    assert set(sub.latest(lambda key: "cf1" in key)) == {"swarm/g/cf1/plan"} and len(decoded) == 1
    assert sub.dropped == {} and sub.received == {"swarm/g/cf1/plan": 1, "swarm/g/cf2/plan": 1}
    sub(_sample("swarm/g/cf2/plan", GOOD))
    assert set(sub.latest()) == {"swarm/g/cf1/plan", "swarm/g/cf2/plan"}  # wanted now: its newest sample
    assert set(sub.latest(lambda key: "cf2" in key)) == {"swarm/g/cf2/plan"}


def test_latest_counts_a_malformed_newest_sample_and_keeps_the_last_good_value(caplog):
    sub = LatestSubscriber(ClockTick)
    sub(_sample("sim/clock", GOOD))
    assert sub.latest()["sim/clock"].tick == 3
    with caplog.at_level(logging.WARNING, logger="groundstation.bus"):
        sub(_sample("sim/clock", b'{"v": 1, "tick": "x", "t_s": 0, "dt_s": 0.1}'))
        assert sub.latest()["sim/clock"].tick == 3
        sub(_sample("sim/clock", b"{"))
        sub(_sample("sim/clock", GOOD, kind=zenoh.SampleKind.DELETE))
        assert sub.latest()["sim/clock"].tick == 3
    assert sub.dropped == {"sim/clock": 2}
    assert len([r for r in caplog.records if "dropping malformed" in r.getMessage()]) == 1
    sub(object())  # a broken sample never raises into zenoh's thread
    assert sub.handler_errors == {"?": 1}
