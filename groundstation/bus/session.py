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
            raise InputError(f"zenoh config file not found: {path}", where="--zenoh-config")
        try:
            cfg = zenoh.Config.from_file(str(path))
        except Exception as exc:  # zenoh raises its own ZError with the parse position
            raise InputError(f"cannot read zenoh config {path}: {zenoh_reason(exc)}", where="--zenoh-config") from None
    else:
        cfg = zenoh.Config()
        cfg.insert_json5("mode", '"peer"')
        cfg.insert_json5("scouting/multicast/enabled", "false")
        # Without an explicit listen list zenoh listens on every interface.
        cfg.insert_json5("listen/endpoints", json.dumps(list(listen) or ["tcp/127.0.0.1:0"]))
    if config_file is not None and listen:
        cfg.insert_json5("listen/endpoints", json.dumps(list(listen)))
    if connect:
        for endpoint in connect:
            if "/" not in endpoint:
                raise InputError(f"expected an endpoint like tcp/127.0.0.1:7447, found {endpoint!r}", where="--connect")
        cfg.insert_json5("connect/endpoints", json.dumps(list(connect)))
    if lease_ms is not None:
        cfg.insert_json5("transport/link/tx/lease", str(int(lease_ms)))
    return cfg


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
