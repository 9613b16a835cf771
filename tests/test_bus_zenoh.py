"""The bus helpers on a real zenoh network: two sessions on loopback, one listening, one connecting.

The sessions are shared by the tests of this module (opening a connecting session takes ~0.5 s); each
test uses its own keys and undeclares what it declared.
"""

from __future__ import annotations

import subprocess
import sys
import threading
from collections.abc import Iterator

import numpy as np
import pytest
import zenoh

from groundstation.bus import keys
from groundstation.bus.payloads import CommandReply, DroneState, KillCommand
from groundstation.bus.qos import qos
from groundstation.bus.query import call, serve
from groundstation.bus.session import close_quietly, free_tcp_port, open_session
from groundstation.bus.subscriber import LivelinessWatcher, subscribe
from groundstation.cli.main import main
from groundstation.errors import InputError

TIMEOUT = 5.0  # s; every wait below returns as soon as its condition holds


@pytest.fixture(scope="module")
def two_sessions() -> Iterator[tuple[zenoh.Session, zenoh.Session]]:
    port = free_tcp_port()
    a = open_session(listen=[f"tcp/127.0.0.1:{port}"])
    b = open_session(connect=[f"tcp/127.0.0.1:{port}"])
    try:
        yield a, b
    finally:
        close_quietly(b)
        close_quietly(a)


def _wait_until_matched(publisher: zenoh.Publisher) -> None:
    matched = threading.Event()
    listener = publisher.declare_matching_listener(lambda status: status.matching and matched.set())
    if not publisher.matching_status.matching:
        assert matched.wait(TIMEOUT), "the subscriber's declaration never reached the publisher"
    listener.undeclare()


def _wait_until_served(session: zenoh.Session, key: str) -> None:
    querier = session.declare_querier(key)
    served = threading.Event()
    listener = querier.declare_matching_listener(lambda status: status.matching and served.set())
    if not querier.matching_status.matching:
        assert served.wait(TIMEOUT), "the queryable's declaration never reached the querying session"
    listener.undeclare()
    querier.undeclare()


def _state(i: int) -> DroneState:
    return DroneState(drone="cf1", stamp_s=0.1 * i, frame_id=i, position=[i, 0, 1], velocity=[0, 0, 0],
                      covariance=np.eye(6) * 1e-4, lost=False)


def test_subscriber_receives_good_payloads_and_counts_bad_ones(two_sessions):
    a, b = two_sessions
    got: list[DroneState] = []
    sub = subscribe(b, keys.ALL_STATES, DroneState, lambda key, state: got.append(state))
    pub = a.declare_publisher(keys.state("cf1"), **qos(keys.state("cf1"), lockstep=True).kwargs())
    _wait_until_matched(pub)
    for i in range(5):
        pub.put(_state(i).encode())
        pub.put(b'{"v": 1, "drone": "cf1"}')        # missing fields
        pub.put(_state(i).encode().replace(b'"v":1', b'"v":99'))  # wrong version
    assert sub.wait_for(lambda c: c["received"].get("swarm/cf1/state") == 5
                        and c["dropped"].get("swarm/cf1/state") == 10, TIMEOUT), sub.decoder.counts()
    assert [s.frame_id for s in got] == [0, 1, 2, 3, 4]  # BLOCK keeps every one, in order
    assert got[3] == _state(3)
    sub.undeclare()


def test_liveliness_token_appears_and_disappears(two_sessions):
    a, b = two_sessions
    seen: list[tuple[str, bool]] = []
    watcher = LivelinessWatcher(b, keys.ALL_ALIVE, lambda key, up: seen.append((key, up)))
    token = a.liveliness().declare_token(keys.alive("cf7"))
    assert watcher.wait_for(lambda alive: keys.alive("cf7") in alive, TIMEOUT)
    token.undeclare()
    assert watcher.wait_for(lambda alive: keys.alive("cf7") not in alive, TIMEOUT)
    assert seen == [("swarm/alive/cf7", True), ("swarm/alive/cf7", False)]
    watcher.undeclare()


def test_tokens_declared_before_the_watcher_are_reported(two_sessions):
    a, b = two_sessions
    token = a.liveliness().declare_token(keys.worker("w1"))
    watcher = LivelinessWatcher(b, keys.ALL_WORKERS)
    assert watcher.wait_for(lambda alive: alive == {"gs/workers/w1"}, TIMEOUT)
    assert [str(r.ok.key_expr) for r in b.liveliness().get(keys.ALL_WORKERS, timeout=TIMEOUT) if r.ok] == ["gs/workers/w1"]
    token.undeclare()
    watcher.undeclare()


def test_queryable_answers_good_requests_and_refuses_bad_ones(two_sessions):
    a, b = two_sessions

    def kill(key: str, request: KillCommand) -> CommandReply:
        if "cf99" in request.drones:
            raise LookupError("cf99")
        return CommandReply(ok=True, message=f"{request.mode}: {', '.join(request.drones)}", drones=request.drones)

    qbl = serve(a, keys.CMD_KILL, KillCommand, kill)
    _wait_until_served(b, keys.CMD_KILL)
    answers = call(b, keys.CMD_KILL, KillCommand(drones=("cf7",)), CommandReply, timeout=TIMEOUT)
    assert [(x.reply.ok, x.reply.message, x.error) for x in answers] == [(True, "land: cf7", None)]
    (bad,) = [x for x in b.get(keys.CMD_KILL, payload=b'{"v": 2, "drones": "cf7"}', timeout=TIMEOUT)]
    assert bad.err is not None and "KillCommand.drones: expected a list" in bad.err.payload.to_string()
    (failed,) = call(b, keys.CMD_KILL, KillCommand(drones=("cf99",)), CommandReply, timeout=TIMEOUT)
    assert failed.reply is None and "internal error: LookupError" in failed.error
    assert call(b, keys.CMD_LAND, None, CommandReply, timeout=0.5) == []  # nobody serves it
    qbl.undeclare()


def test_an_error_reply_that_is_not_utf8_is_an_answer_not_a_traceback(two_sessions):
    a, b = two_sessions
    key = "gs/test/err"
    qbl = a.declare_queryable(key, lambda query: query.reply_err(b"\xff\xfe bad " + b"x" * 2000))
    _wait_until_served(b, key)
    (answer,) = call(b, key, None, CommandReply, timeout=TIMEOUT)
    assert answer.reply is None and answer.error.startswith("\ufffd\ufffd bad x") and len(answer.error) == 500
    qbl.undeclare()


def test_qos_probe_measures_both_congestion_controls_between_two_processes():
    """The command behind docs/bus.md's QoS numbers runs, and BLOCK delivers everything."""
    result = subprocess.run([sys.executable, "-m", "groundstation.bus.qos_probe", "--messages", "300", "--rate", "300"],
                            capture_output=True, text=True, timeout=120)
    assert result.returncode == 0, result.stderr
    lines = result.stdout.splitlines()
    assert [line.split()[0] for line in lines] == ["DROP", "DROP", "BLOCK", "BLOCK"]
    assert all("300/300 delivered (100.0%)" in line for line in lines[2:])


def test_a_free_port_for_a_hub_lies_below_the_kernels_ephemeral_ports(tmp_path):
    """A peer that connects before the hub listens cannot be handed the hub's port as its own source port."""
    from groundstation.bus.session import _ephemeral_ports_start

    low = _ephemeral_ports_start()
    ports = {free_tcp_port() for _ in range(20)}
    assert all(1024 <= p < low for p in ports) and len(ports) > 1
    (tmp_path / "range").write_text("40000\t60999\n")
    assert _ephemeral_ports_start(tmp_path / "range") == 40000
    assert _ephemeral_ports_start(tmp_path / "missing") == 49152


def test_a_session_that_cannot_open_is_an_input_error_naming_the_option(tmp_path, capsys):
    with pytest.raises(InputError) as refused:  # an address this machine does not have
        open_session(listen=["tcp/192.0.2.1:7447"])
    assert refused.value.where == "--listen" and "192.0.2.1:7447" in str(refused.value)
    assert ".rs:" not in str(refused.value)  # zenoh's Rust source locations are left out
    broken = tmp_path / "zenoh.json5"
    broken.write_text("{ mode: ")
    with pytest.raises(InputError) as unreadable:
        open_session(config_file=broken)
    assert unreadable.value.where == "--zenoh-config" and ".rs:" not in str(unreadable.value)
    with pytest.raises(SystemExit) as exit_:  # through the CLI: a message and exit 2, no traceback
        main(["status", "--zenoh-config", str(broken)])
    err = capsys.readouterr().err
    assert exit_.value.code == 2 and "--zenoh-config" in err and "Traceback" not in err


@pytest.mark.parametrize(("option", "endpoint"), [
    ("listen", "garbage"), ("listen", "tcp/127.0.0.1"), ("connect", "tcp/127.0.0.1:99999"), ("connect", "/x:1"),
    ("connect", "udp/:7447"), ("connect", "tcp/127.0.0.1:port?iface=lo"), ("connect", "tcp/127.0.0.1:\u00b2"),
    ("listen", "tcp/127.0.0.1:\uff17\uff14\uff14\uff17"),
])
def test_a_malformed_endpoint_is_refused_naming_the_option_before_zenoh_sees_it(option, endpoint):
    with pytest.raises(InputError) as refused:
        open_session(**{option: [endpoint]})
    assert refused.value.where == f"--{option}" and repr(endpoint) in str(refused.value)


def test_well_formed_endpoints_pass_the_check():
    from groundstation.bus.session import check_endpoint

    for endpoint in ("tcp/127.0.0.1:7447", "tcp/[::1]:0", "tcp/localhost:7447?iface=lo", "unixsock-stream//tmp/gs.sock",
                     "udp/127.0.0.1:7447#rel=1"):
        assert check_endpoint(endpoint, "--connect") == endpoint


def test_a_process_given_a_malformed_endpoint_exits_2_without_a_traceback(capsys):
    with pytest.raises(SystemExit) as exit_:
        main(["sim", "mission_files/demo.yaml", "--listen", "garbage"])
    err = capsys.readouterr().err
    assert exit_.value.code == 2 and "--listen" in err and "garbage" in err and "Traceback" not in err
