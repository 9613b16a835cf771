"""Steps a World in a thread so that sim time follows wall-clock time (times `speed`).

This is the wall-clock mode of the sim: drones reached over UDP or by a radio
manager need sim time to pass at the rate their setpoints arrive (the commander
watchdog counts sim seconds). Other threads read the world under `lock` and
block on `wait_until(predicate, timeout)`, which is re-checked after every
batch of steps, never by sleeping. When the machine cannot keep up, the loop
steps as fast as it can and, if it falls more than `max_lag_s` behind, lets
wall time go (counted in `lag_resets`) rather than run a burst.

`wake_period_s` (sim s, a multiple of the physics step) makes the loop wake once per period and run that
period's steps at its end: with the motion-capture period, each wake ends on a frame, so every frame still
goes out when wall time reaches its capture time, and a packet that arrives in between is still delivered
at the step of its arrival time (it is in the air before those steps run). What changes is only that the
sim does not wake the machine at the physics rate (480 Hz against 120 Hz: on a shared machine each wake
preempts a planner).
"""

from __future__ import annotations

import math
import threading
import time
from collections.abc import Callable

from sim_backend.world import World


class RealTimeLoop:
    """`start()`, `stop()`; `on_step(world)` runs in the loop thread after each physics step, under the lock."""

    def __init__(
        self,
        world: World,
        *,
        speed: float = 1.0,
        on_step: Callable[[World], None] | None = None,
        max_lag_s: float = 0.25,
        wake_period_s: float | None = None,
    ) -> None:
        if not speed > 0:
            raise ValueError(f"speed must be positive, found {speed}")
        if wake_period_s is not None and not wake_period_s >= world.dt - 1e-12:
            raise ValueError(f"wake_period_s must be at least the physics step {world.dt}, found {wake_period_s}")
        self.world = world
        self.speed = speed
        self.on_step = on_step
        self.max_lag_s = max_lag_s
        self.wake_period_s = world.dt if wake_period_s is None else wake_period_s
        self.wakes = 0
        self.lag_resets = 0
        self.error: BaseException | None = None
        self.lock = threading.Lock()
        self._changed = threading.Condition(self.lock)
        self._stop = threading.Event()
        self._thread: threading.Thread | None = None

    def start(self) -> None:
        if self._thread is None:
            self._thread = threading.Thread(target=self._run, name="sim-world", daemon=True)
            self._thread.start()

    def stop(self) -> None:
        self._stop.set()
        if self._thread is not None:
            self._thread.join(timeout=5.0)
            self._thread = None

    def wait_until(self, predicate: Callable[[World], bool], timeout: float) -> bool:
        """Block until predicate(world) is true (checked under the lock after each batch of steps) or timeout."""
        deadline = time.monotonic() + timeout
        with self._changed:
            while not predicate(self.world):
                remaining = deadline - time.monotonic()
                if remaining <= 0 or self.error is not None:
                    return False
                self._changed.wait(remaining)
            return True

    def _run(self) -> None:
        world = self.world
        wall0, sim0 = time.monotonic(), world.time
        try:
            while not self._stop.is_set():
                target = sim0 + (time.monotonic() - wall0) * self.speed
                if target - world.time > self.max_lag_s:
                    self.lag_resets += 1
                    wall0, sim0 = time.monotonic(), world.time
                    target = sim0
                with self._changed:
                    while world.time + world.dt <= target:
                        world.step()
                        if self.on_step is not None:
                            self.on_step(world)
                    self._changed.notify_all()
                self.wakes += 1
                # sleep until the end of the next wake period is due (or stop is asked)
                period = self.wake_period_s
                next_end = max(world.time + world.dt, (math.floor(world.time / period + 1e-9) + 1) * period)
                next_due = wall0 + (next_end - sim0) / self.speed
                self._stop.wait(max(0.0, next_due - time.monotonic()))
        except BaseException as exc:  # surfaced to waiters instead of dying silently in a thread
            self.error = exc
            with self._changed:
                self._changed.notify_all()

    def __enter__(self) -> RealTimeLoop:
        self.start()
        return self

    def __exit__(self, *exc: object) -> None:
        self.stop()
