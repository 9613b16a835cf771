"""A process's work queue read in batches, with what a newer item of the same kind makes stale left out.

In wall-clock mode a process that falls behind its inputs (a machine busier than it can take) would
otherwise work through its queue in order, first in first out: every later setpoint then waits behind
frames nobody needs any more, and the latency grows without bound (seconds, on a loaded 2-core
machine). Taking everything queued at once and handling only the newest frame, and the newest setpoint
of each drone, bounds it by one batch instead: what the drones receive is as fresh as the machine allows.
Lockstep processes never skip (supersedes=None): each tick's traffic counts there, and the sim waits for them.

The queue is a queue.Queue, not a queue.SimpleQueue: on CPython 3.11 a SimpleQueue.get(timeout=...) in the
main thread can block for good once a signal handler runs for longer than what is left of the timeout (the
SIGTERM that stops the process then leaves it waiting forever). A process's main loop waits on its queue,
so every queue it waits on with a timeout is a queue.Queue.

    work = WorkQueue(supersedes=None if lockstep else lambda item: item[0] if item[0] == "frame" else None)
    subscribe(..., lambda key, frame: work.put(("frame", frame)))
    for item in work.take(timeout=0.1):       # [] when nothing came
        ...
    log.info("%d left out behind newer ones", work.left_out)
"""

from __future__ import annotations

import queue
from collections.abc import Callable, Hashable, Sequence
from typing import Generic, TypeVar

T = TypeVar("T")


class WorkQueue(Generic[T]):
    """Thread-safe put(item); take(timeout) -> the batch to handle; left_out counts the superseded items.

    supersedes(item) -> a key (a later item of the same key makes this one stale) or None (never stale);
    supersedes None: nothing is ever left out."""

    def __init__(self, supersedes: Callable[[T], Hashable | None] | None = None) -> None:
        self.supersedes = supersedes
        self.left_out = 0
        self._queue: queue.Queue[T] = queue.Queue()

    def put(self, item: T) -> None:
        self._queue.put(item)

    def take(self, timeout: float) -> list[T]:
        """Everything queued once the first item arrives (within timeout s, else []), in arrival order,
        less what a later item supersedes."""
        try:
            batch = drain(self._queue, self._queue.get(timeout=timeout))
        except queue.Empty:
            return []
        if self.supersedes is None:
            return batch
        kept = newest_only(batch, self.supersedes)
        self.left_out += len(batch) - len(kept)
        return kept


def drain(work: queue.Queue[T], first: T) -> list[T]:
    """`first` and everything queued behind it at this moment, in arrival order."""
    batch = [first]
    while True:
        try:
            batch.append(work.get_nowait())
        except queue.Empty:
            return batch


def newest_only(batch: Sequence[T], key: Callable[[T], Hashable | None]) -> list[T]:
    """The batch in its order, less every item that a later item of the same key supersedes.

    key(item) None: the item is never superseded (commands, events: each one counts)."""
    last = {}
    for i, item in enumerate(batch):
        k = key(item)
        if k is not None:
            last[k] = i
    return [item for i, item in enumerate(batch) if (k := key(item)) is None or last[k] == i]
