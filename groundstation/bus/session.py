"""Opening zenoh sessions the way this project needs them.

The default is an embedded network: peer mode, TCP on 127.0.0.1 only and
multicast scouting off, so nothing leaves the machine and no router has to be
installed. `connect` endpoints or a zenoh config file join other hosts.
"""

from __future__ import annotations

import json
import random
import re
import socket
from collections.abc import Sequence
from pathlib import Path

import zenoh

from groundstation.errors import InputError

_LOG_INITIALISED = False


def free_tcp_port() -> int:
    """A TCP port on 127.0.0.1 that is free now (zenoh does not report the port behind ':0'), below the kernel's
    ephemeral range: peers start connecting before the listener is up, and a connect to a port inside that range
    can be given the same port as its own source and connect to itself (TCP self-connect: zenoh logs
    CONNECTION_TO_SELF, then the listener finds its port taken; seen with forked `gs launch` children)."""
    low = _ephemeral_ports_start()
    # SystemRandom: leaves the global generator, which seeded code may rely on, untouched
    for port in random.SystemRandom().sample(range(max(1024, low - 16384), low), 64):
        with socket.socket(socket.AF_INET, socket.SOCK_STREAM) as s:
            try:
                s.bind(("127.0.0.1", port))
            except OSError:
                continue
            return port
    raise OSError(f"no free TCP port on 127.0.0.1 below {low} in 64 tries")


def _ephemeral_ports_start(path: Path = Path("/proc/sys/net/ipv4/ip_local_port_range")) -> int:
    """The first port the kernel hands out for outgoing connections (Linux; elsewhere the IANA range's 49152)."""
    try:
        return int(path.read_text().split()[0])
    except (OSError, ValueError, IndexError):
        return 49152


_PORTED = ("tcp", "udp", "tls", "quic", "ws")  # zenoh's link protocols whose address is HOST:PORT


def split_endpoint(endpoint: str, where: str) -> tuple[str, str, int | None]:
    """(protocol, host, port) of a zenoh endpoint, <protocol>/<address>[?metadata][#config]; tcp, udp, tls, quic
    and ws need HOST:PORT with a port in 0-65535 (ASCII digits: str.isdigit also takes digits int() cannot read),
    the others have no port (None). Refused here, naming the option (`where`), rather than by zenoh with a
    traceback or, for a port it cannot use, by silently never connecting."""
    protocol, sep, rest = endpoint.partition("/")
    address = re.split(r"[?#]", rest, maxsplit=1)[0]
    host, colon, port = address.rpartition(":")
    if sep and protocol and address and protocol not in _PORTED:
        return protocol, address, None
    if sep and protocol and colon and host and re.fullmatch(r"[0-9]{1,5}", port) and int(port) <= 65535:
        return protocol, host, int(port)
    shown = endpoint if len(endpoint) <= 80 else endpoint[:77] + "..."
    raise InputError(f"expected an endpoint like tcp/127.0.0.1:7447 (a port 0-65535), found {shown!r}", where=where)


def check_endpoint(endpoint: str, where: str) -> str:
    """`endpoint` when split_endpoint takes it."""
    split_endpoint(endpoint, where)
    return endpoint


def session_config(
    listen: Sequence[str] = (),
    connect: Sequence[str] = (),
    *,
    config_file: str | Path | None = None,
    lease_ms: int | None = None,
) -> zenoh.Config:
    """A zenoh config: from `config_file` if given, else loopback peer mode without multicast.

    `listen`/`connect` are zenoh endpoints such as "tcp/127.0.0.1:7450". `lease_ms`
    shortens the link lease so that a frozen peer is noticed within about that time.
    """
    if config_file is not None:
        path = Path(config_file)
        if not path.is_file():
            what = "is a directory, not a zenoh config file" if path.is_dir() else "zenoh config file not found"
            raise InputError(f"{what}: {path}", where="--zenoh-config")
        try:
            cfg = zenoh.Config.from_file(str(path))
        except Exception as exc:  # zenoh raises its own ZError with the parse position
            raise InputError(f"cannot read zenoh config {path}: {zenoh_reason(exc)}", where="--zenoh-config") from None
    else:
        cfg = zenoh.Config()
        cfg.insert_json5("mode", '"peer"')
        cfg.insert_json5("scouting/multicast/enabled", "false")
    listen = [check_endpoint(e, "--listen") for e in listen]
    connect = [check_endpoint(e, "--connect") for e in connect]
    if config_file is None:
        # Without an explicit listen list zenoh listens on every interface.
        _insert(cfg, "listen/endpoints", listen or ["tcp/127.0.0.1:0"], "--listen")
    elif listen:
        _insert(cfg, "listen/endpoints", listen, "--listen")
    if connect:
        _insert(cfg, "connect/endpoints", connect, "--connect")
    if lease_ms is not None:
        cfg.insert_json5("transport/link/tx/lease", str(int(lease_ms)))
    return cfg


def _insert(cfg: zenoh.Config, path: str, endpoints: list[str], where: str) -> None:
    try:
        cfg.insert_json5(path, json.dumps(endpoints))
    except zenoh.ZError as exc:  # a form zenoh refuses that check_endpoint lets through
        raise InputError(f"zenoh refuses {', '.join(endpoints)}: {zenoh_reason(exc)}", where=where) from None


def open_session(
    listen: Sequence[str] = (),
    connect: Sequence[str] = (),
    *,
    config_file: str | Path | None = None,
    lease_ms: int | None = None,
) -> zenoh.Session:
    """Open a zenoh session with `session_config`; zenoh's own logging kept to errors."""
    global _LOG_INITIALISED
    if not _LOG_INITIALISED:
        zenoh.init_log_from_env_or("error")
        _LOG_INITIALISED = True
    config = session_config(listen, connect, config_file=config_file, lease_ms=lease_ms)
    try:
        return zenoh.open(config)
    except zenoh.ZError as exc:  # an endpoint that cannot be bound or reached, a config zenoh refuses
        where = "--zenoh-config" if config_file is not None else "--listen" if listen else "--connect" if connect \
            else "zenoh"
        raise InputError(f"cannot open the zenoh session: {zenoh_reason(exc)}", where=where) from None


def zenoh_reason(exc: Exception) -> str:
    """zenoh's message without the Rust source locations it appends (' at /root/.cargo/.../x.rs:338.')."""
    return re.sub(r"\s+at \S+\.rs:\d+\.?", "", str(exc)).strip()


def close_quietly(session: zenoh.Session) -> None:
    """Close a session; zenoh may time out closing towards a frozen peer, which must not crash a shutdown."""
    try:
        session.close()
    except Exception:  # ZError('close operation timed out!') after a peer froze
        pass
