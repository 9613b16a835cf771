"""CRTP over UDP: each virtual Crazyflie listens on a UDP port, in the framing of cflib's udp driver.

What cflib 0.1.34's UdpDriver (cflib/crtp/udpdriver.py) really does: it
connects a datagram socket to udp://host:port, sends no connect byte, and
sends each CRTP packet as one datagram: the header byte then the payload, no
prefix, suffix or checksum. Its scan probes ports 19850-19859 with the single
byte 0xFF (a link-control null packet) and counts any reply as a Crazyflie;
this server answers that probe with 0xFF. Replies go back to the sender's
address, which is what the driver's receive thread reads.

Drone i (0-based, mission order) listens on udp://127.0.0.1:19850+i by default,
the CrazySim convention. One thread serves every socket; a datagram is handed
to the drone's thread-safe `receive`, and the drone handles it at its next
physics step.
"""

from __future__ import annotations

import selectors
import socket
import threading

from sim_backend.crazyflie import VirtualCrazyflie

DEFAULT_HOST = "127.0.0.1"
DEFAULT_BASE_PORT = 19850
_PROBE = b"\xff"


def default_udp_uri(index: int, host: str = DEFAULT_HOST, base_port: int = DEFAULT_BASE_PORT) -> str:
    """The URI of drone `index` (0-based): udp://127.0.0.1:19850+index by default."""
    return f"udp://{host}:{base_port + index}"


class CrtpUdpServer:
    """UDP endpoints for virtual Crazyflies. `add` binds a socket; `start` serves them all from one thread."""

    def __init__(self, host: str = DEFAULT_HOST, base_port: int = DEFAULT_BASE_PORT) -> None:
        self.host = host
        self.base_port = base_port
        self.datagrams: dict[str, int] = {}
        self._sockets: dict[str, socket.socket] = {}
        self._selector = selectors.DefaultSelector()
        self._wake_r, self._wake_w = socket.socketpair()
        self._selector.register(self._wake_r, selectors.EVENT_READ, None)
        self._thread: threading.Thread | None = None
        self._stop = threading.Event()

    def add(self, cf: VirtualCrazyflie, port: int | None = None) -> int:
        """Listen for `cf` on `port` (default base_port + how many drones were added before; 0: any free
        port). Returns the bound port. An OSError (port taken) propagates with the port named."""
        if cf.name in self._sockets:
            raise ValueError(f"{cf.name} already has a UDP endpoint")
        wanted = self.base_port + len(self._sockets) if port is None else port
        sock = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
        try:
            sock.bind((self.host, wanted))
        except OSError as exc:
            sock.close()
            raise OSError(exc.errno, f"cannot listen for {cf.name} on udp://{self.host}:{wanted}: {exc.strerror}") from exc
        sock.setblocking(False)
        self._sockets[cf.name] = sock
        self.datagrams[cf.name] = 0
        self._selector.register(sock, selectors.EVENT_READ, cf)
        return int(sock.getsockname()[1])

    def uri_of(self, name: str) -> str:
        host, port = self._sockets[name].getsockname()
        return f"udp://{host}:{port}"

    def start(self) -> None:
        if self._thread is not None:
            return
        self._thread = threading.Thread(target=self._serve, name="crtp-udp", daemon=True)
        self._thread.start()

    def _serve(self) -> None:
        while not self._stop.is_set():
            for key, _ in self._selector.select():
                cf = key.data
                if cf is None:  # woken by close()
                    continue
                sock: socket.socket = key.fileobj  # type: ignore[assignment]
                try:
                    data, sender = sock.recvfrom(1024)
                except (BlockingIOError, ConnectionError):
                    continue
                self.datagrams[cf.name] += 1
                if data == _PROBE:
                    sock.sendto(_PROBE, sender)
                    continue
                cf.receive(data)

    def close(self) -> None:
        """Stop serving and close every socket."""
        self._stop.set()
        self._wake_w.send(b"x")
        if self._thread is not None:
            self._thread.join(timeout=5.0)
        for sock in self._sockets.values():
            self._selector.unregister(sock)
            sock.close()
        self._sockets.clear()
        self._selector.close()
        self._wake_r.close()
        self._wake_w.close()

    def __enter__(self) -> CrtpUdpServer:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()
