"""The bounded queue between zenoh's callbacks and the dashboard's logging thread.

`put` never blocks, so a slow dashboard can never hold up zenoh's receive thread (and through it,
with BLOCK congestion control, every publisher): when the queue holds `capacity` items, the oldest
*droppable* item (a state, plan, setpoint, track or stats frame: the next one supersedes it) is
dropped and counted. Items that must not be lost (events, phases, patterns) are never dropped
while the queue holds a droppable one; only a queue full of them (a flood of events) drops the
newest, counted too.
"""

from __future__ import annotations

import threading
from collections import deque
from typing import Any


class FrameQueue:
    """Order-preserving bounded queue: put(item, droppable) from any thread, drain() on the consumer's."""

    def __init__(self, capacity: int = 4096) -> None:
        if capacity < 1:
            raise ValueError(f"queue capacity must be at least 1, found {capacity}")
        self.capacity = capacity
        self._items: deque[tuple[bool, Any]] = deque()
        self._droppable = 0
        self._dropped = 0
        self._closed = False
        self._cond = threading.Condition()

    def put(self, item: Any, *, droppable: bool = True) -> bool:
        """Enqueue `item`; False when it (or an older frame) had to be dropped to make room."""
        with self._cond:
            room = True
            if len(self._items) >= self.capacity:
                room = False
                self._dropped += 1
                if self._droppable == 0:
                    return False  # full of must-keep items: the new one goes
                self._drop_oldest_droppable()
            self._items.append((droppable, item))
            self._droppable += droppable
            self._cond.notify()
            return room

    def _drop_oldest_droppable(self) -> None:
        for i, (droppable, _) in enumerate(self._items):
            if droppable:
                del self._items[i]
                self._droppable -= 1
                return

    def drain(self, timeout: float | None = None, limit: int | None = None) -> list[Any]:
        """The oldest `limit` items queued (all for None), oldest first, waiting up to `timeout` s for at
        least one item (or close())."""
        with self._cond:
            self._cond.wait_for(lambda: self._items or self._closed, timeout)
            count = len(self._items) if limit is None else min(limit, len(self._items))
            items = []
            for _ in range(count):
                droppable, item = self._items.popleft()
                self._droppable -= droppable
                items.append(item)
            return items

    def discard_droppable(self) -> int:
        """Drop every droppable item now (counted as dropped); what must be kept stays. Returns how many."""
        with self._cond:
            kept = deque((d, item) for d, item in self._items if not d)
            gone = len(self._items) - len(kept)
            self._items, self._droppable = kept, 0
            self._dropped += gone
            return gone

    def close(self) -> None:
        """Wake a waiting drain(); later drains return what is left without waiting."""
        with self._cond:
            self._closed = True
            self._cond.notify_all()

    @property
    def dropped(self) -> int:
        """Frames dropped since the queue was made."""
        with self._cond:
            return self._dropped

    def __len__(self) -> int:
        with self._cond:
            return len(self._items)
