"""Which live planner worker plans which drone: the sequencer's dispatch bookkeeping (no bus here).

Workers announce themselves (gs/workers/<worker>, WorkerAnnouncement: capacity, drones it already
plans); the sequencer places every drone that needs a planner on the live worker with the most
spare capacity (first announced wins a tie), and keeps an epoch that grows with every assignment so
a worker can refuse a stale request. When a worker dies its drones are orphans: the mission policy
(workers.on_death) lands them or places them again with `plan`.
"""

from __future__ import annotations

from collections.abc import Iterable, Sequence
from dataclasses import dataclass, field

from groundstation.bus.payloads import WorkerAnnouncement


@dataclass
class WorkerRecord:
    """A live worker as the sequencer knows it: announced capacity, and the drones it plans."""

    name: str
    capacity: int
    host: str = ""
    pid: int = 0
    device: str = "cpu"
    drones: list[str] = field(default_factory=list)

    @property
    def spare(self) -> int:
        return max(0, self.capacity - len(self.drones))


class Dispatch:
    """drone -> worker for the drones of one mission, in mission order."""

    def __init__(self, drones: Sequence[str]) -> None:
        self.drones = tuple(drones)
        self.workers: dict[str, WorkerRecord] = {}  # in order of announcement
        self.owner: dict[str, str] = {}
        self.retired: set[str] = set()  # drones that left the swarm for good: never placed again
        self.epoch = 0

    def join(self, announcement: WorkerAnnouncement) -> list[str]:
        """Register a worker; it keeps the drones it already plans unless another worker has them.

        Returns the drones it claims that it must give up (owned elsewhere, retired, or not in this
        mission): the caller revokes them from it.
        """
        record = WorkerRecord(announcement.worker, announcement.capacity, announcement.host, announcement.pid,
                              announcement.device)
        self.workers[record.name] = record
        refused = []
        for drone in announcement.drones:
            if drone in self.drones and drone not in self.retired and self.owner.get(drone) in (None, record.name):
                self.owner[drone] = record.name
                record.drones.append(drone)
            else:
                refused.append(drone)
        return refused

    def lose(self, worker: str) -> list[str]:
        """The worker died: forget it. Returns the drones it planned (now without a planner), mission order."""
        record = self.workers.pop(worker, None)
        if record is None:
            return []
        for drone in record.drones:
            self.owner.pop(drone, None)
        return [d for d in self.drones if d in record.drones]

    def unplaced(self) -> list[str]:
        """Drones that need a planner: neither owned nor retired, in mission order."""
        return [d for d in self.drones if d not in self.owner and d not in self.retired]

    def plan(self, drones: Iterable[str]) -> list[tuple[str, tuple[str, ...]]]:
        """Where to place `drones`: [(worker, drones)], each drone on the live worker with the most spare
        capacity at that point; drones that fit nowhere are left out. Changes nothing."""
        spare = {name: record.spare for name, record in self.workers.items()}
        placed: dict[str, list[str]] = {}
        for drone in drones:
            best = max(spare, key=lambda name: spare[name], default=None)  # max keeps the first of equals
            if best is None or spare[best] == 0:
                continue
            spare[best] -= 1
            placed.setdefault(best, []).append(drone)
        return [(worker, tuple(ds)) for worker, ds in placed.items()]

    def next_epoch(self) -> int:
        self.epoch += 1
        return self.epoch

    def assign(self, worker: str, drones: Iterable[str]) -> None:
        """The worker accepted these drones."""
        record = self.workers[worker]
        for drone in drones:
            previous = self.owner.get(drone)
            if previous is not None and previous != worker and previous in self.workers:
                self.workers[previous].drones.remove(drone)
            self.owner[drone] = worker
            if drone not in record.drones:
                record.drones.append(drone)

    def release(self, drone: str) -> str | None:
        """The drone no longer has a planner (revoked); returns the worker that had it."""
        worker = self.owner.pop(drone, None)
        if worker is not None and worker in self.workers and drone in self.workers[worker].drones:
            self.workers[worker].drones.remove(drone)
        return worker

    def retire(self, drone: str) -> str | None:
        """The drone left the swarm for good (killed, landed, crashed); returns the worker that had it."""
        self.retired.add(drone)
        return self.release(drone)
