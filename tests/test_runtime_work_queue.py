"""A process's work queue in wall-clock mode: taken in batches, superseded frames and setpoints left out."""

from __future__ import annotations

import queue
import subprocess
import sys
import textwrap

from groundstation.processes.radio import _superseding
from groundstation.processes.tracker import _frames
from groundstation.processes.work_queue import WorkQueue, drain, newest_only


def test_drain_takes_everything_queued_in_order() -> None:
    work: queue.Queue[int] = queue.Queue()
    for i in range(1, 5):
        work.put(i)
    assert drain(work, 0) == [0, 1, 2, 3, 4]
    assert work.empty()
    assert drain(work, 7) == [7]


def test_newest_only_keeps_the_last_of_each_key_in_place_and_every_unkeyed_item() -> None:
    batch = [("frame", 1), ("cmd", "takeoff"), ("frame", 2), ("cmd", "land"), ("frame", 3)]
    kept = newest_only(batch, key=lambda item: item[0] if item[0] == "frame" else None)
    assert kept == [("cmd", "takeoff"), ("cmd", "land"), ("frame", 3)]
    assert newest_only([], key=lambda item: item) == []


def test_the_radio_keeps_each_drones_newest_setpoint_the_newest_frame_and_every_command() -> None:
    batch = [("frame", "mocap/frame", "f1"), ("setpoint", "swarm/cf1/setpoint", "a1"),
             ("setpoint", "swarm/cf2/setpoint", "b1"), ("command", "radio/cmd", "takeoff"),
             ("setpoint", "swarm/cf1/setpoint", "a2"), ("frame", "mocap/frame", "f2"),
             ("command", "radio/cmd", "land"), ("token", "swarm/alive/cf1", False)]
    kept = newest_only(batch, key=_superseding)
    assert [payload for _, _, payload in kept] == ["b1", "takeoff", "a2", "f2", "land", False]


def test_a_work_queue_hands_out_batches_less_what_is_superseded_and_counts_it() -> None:
    work: WorkQueue[tuple[str, int]] = WorkQueue(_frames)
    assert work.take(timeout=0.0) == []
    for item in [("frame", 1), ("tick", 10), ("frame", 2), ("frame", 3)]:
        work.put(item)
    assert work.take(timeout=0.0) == [("tick", 10), ("frame", 3)]
    assert work.left_out == 2
    work.put(("frame", 4))
    assert work.take(timeout=0.0) == [("frame", 4)]
    assert work.left_out == 2


def test_a_lockstep_work_queue_leaves_nothing_out() -> None:
    work: WorkQueue[tuple[str, int]] = WorkQueue(None)
    for item in [("frame", 1), ("frame", 2)]:
        work.put(item)
    assert work.take(timeout=0.0) == [("frame", 1), ("frame", 2)]
    assert work.left_out == 0


# A process's main loop waiting on its queue while SIGTERM arrives; the handler (logging, on a loaded machine)
# outlasts the wait's timeout. On CPython 3.11 a queue.SimpleQueue here blocks for good after the first such
# signal: the stopped worker of tests/test_e2e_join.py never exited.
SIGNALLED_LOOP = textwrap.dedent("""
    import signal, threading, time
    from groundstation.processes.work_queue import WorkQueue

    work = WorkQueue(None)
    stop = threading.Event()
    handled = []

    def on_signal(signum, frame):
        handled.append(signum)
        time.sleep(0.03)  # longer than the 0.02 s the loop waits
        if len(handled) == 50:
            stop.set()
        else:
            signal.setitimer(signal.ITIMER_REAL, 0.013)  # the next one, once this handler is done

    signal.signal(signal.SIGALRM, on_signal)
    signal.setitimer(signal.ITIMER_REAL, 0.013)
    while not stop.is_set():
        work.take(timeout=0.02)
    print("stopped after", len(handled), "signals")
""")


def test_a_loop_waiting_on_a_work_queue_still_stops_when_signal_handlers_outlast_its_timeout() -> None:
    try:
        done = subprocess.run([sys.executable, "-c", SIGNALLED_LOOP], capture_output=True, text=True, timeout=30)
    except subprocess.TimeoutExpired:
        raise AssertionError("the loop never saw its stop: take() blocked past its timeout") from None
    assert done.returncode == 0, done.stderr
    assert "stopped after 50 signals" in done.stdout
