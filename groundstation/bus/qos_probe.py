"""Measure what DROP and BLOCK deliver between two processes on loopback (the numbers in docs/bus.md).

    python -m groundstation.bus.qos_probe            # prints one line per (congestion control, rate)

A child process subscribes and counts (it is killed at the end); the parent publishes Plan
payloads (H = 15, ~4 KiB), once flat out (what a lockstep sim produces) and once paced at the
runtime's realtime rate (15 drones' plans at 10 Hz: 150 msg/s; --rate changes it).
"""

from __future__ import annotations

import argparse
import subprocess
import sys
import threading
import time

import numpy as np
import zenoh

from groundstation.bus import keys
from groundstation.bus.payloads import Plan
from groundstation.bus.session import close_quietly, free_tcp_port, open_session

_KEY = keys.plan("probe", "cf1")
_MARK = "probe/mark"  # sent with BLOCK after each batch: same session and priority, so it arrives after the batch


def _child(port: int) -> None:
    """Subscriber: counts samples on _KEY; after each mark, once the count has settled, prints it."""
    session = open_session(connect=[f"tcp/127.0.0.1:{port}"])
    count = [0]
    marked = threading.Semaphore(0)
    session.declare_subscriber(_KEY, lambda sample: count.__setitem__(0, count[0] + 1))
    session.declare_subscriber(_MARK, lambda sample: marked.release())
    print("ready", flush=True)
    while True:
        marked.acquire()
        # zenoh may run the last samples' callbacks on another thread just after the mark's: let them land
        settled = -1
        while settled != count[0]:
            settled = count[0]
            time.sleep(0.05)
        print(settled, flush=True)
        count[0] -= settled


def _plan(i: int, rng: np.random.Generator) -> bytes:
    root = rng.normal(size=(16, 3, 3))  # a covariance is R R^T: a Plan refuses any other matrix
    return Plan(drone="cf1", group="probe", worker="probe", cycle=i, tick=i, stamp_s=0.1 * i, dt_s=0.1,
                trajectory=rng.normal(size=(16, 3)), covariance=root @ root.transpose(0, 2, 1),
                planner_hz=10.0).encode()


def _wait_matched(publisher: zenoh.Publisher) -> None:
    matched = threading.Event()
    listener = publisher.declare_matching_listener(lambda status: status.matching and matched.set())
    if not publisher.matching_status.matching and not matched.wait(10.0):
        raise RuntimeError("the probe's subscriber never matched")
    listener.undeclare()


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--messages", type=int, default=5000)
    parser.add_argument("--rate", type=float, default=150.0, help="paced publishing rate, msg/s")
    parser.add_argument("--child", type=int, help=argparse.SUPPRESS)
    args = parser.parse_args()
    if args.child is not None:
        _child(args.child)
        return
    port = free_tcp_port()
    session = open_session(listen=[f"tcp/127.0.0.1:{port}"])
    child = subprocess.Popen([sys.executable, "-m", "groundstation.bus.qos_probe", "--child", str(port)],
                             stdout=subprocess.PIPE, text=True)
    try:
        assert child.stdout is not None
        assert child.stdout.readline().strip() == "ready"
        rng = np.random.default_rng(0)
        payloads = [_plan(i, rng) for i in range(args.messages)]
        paced = payloads[: max(1, int(args.rate * 3))]  # 3 s of paced publishing
        marker = session.declare_publisher(_MARK, congestion_control=zenoh.CongestionControl.BLOCK, express=True)
        _wait_matched(marker)
        for name, cc in (("DROP", zenoh.CongestionControl.DROP), ("BLOCK", zenoh.CongestionControl.BLOCK)):
            pub = session.declare_publisher(_KEY, congestion_control=cc, express=True)
            _wait_matched(pub)
            for label, batch, period in (("flat out", payloads, 0.0), (f"{args.rate:g} msg/s", paced, 1.0 / args.rate)):
                start = time.perf_counter()
                for k, data in enumerate(batch):
                    if period:
                        while time.perf_counter() < start + k * period:
                            time.sleep(period / 4)
                    pub.put(data)
                elapsed = time.perf_counter() - start
                marker.put(b"")
                got = int(child.stdout.readline())
                print(f"{name:5s} {label:>12s}: {got}/{len(batch)} delivered ({got / len(batch):.1%}), "
                      f"{len(batch) / elapsed:,.0f} msg/s published, {len(batch[0])} B each")
            pub.undeclare()
    finally:
        child.kill()
        child.wait(timeout=10)
        close_quietly(session)


if __name__ == "__main__":
    main()
