"""A process's work queue read in batches, with what a newer item of the same kind makes stale left out.

In wall-clock mode a process that falls behind its inputs (a machine busier than it can take) would
otherwise work through its queue in order, first in first out: every later setpoint then waits behind
frames nobody needs any more, and the latency grows without bound (seconds, on a loaded 2-core
machine). Taking everything queued at once and handling only the newest frame, and the newest setpoint
of each drone, bounds it by one batch instead: what the drones receive is as fresh as the machine allows.
Lockstep processes never skip: each tick's traffic counts there, and the sim waits for them anyway.

    batch = drain(work, first=work.get(timeout=0.1))
    for item in newest_only(batch, key=lambda item: item[0] if item[0] == "frame" else None):
        ...
"""

from __future__ import annotations

import queue
from collections.abc import Callable, Hashable, Sequence
from typing import TypeVar

T = TypeVar("T")


def drain(work: queue.SimpleQueue[T], first: T) -> list[T]:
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
