"""The lockstep barrier: when has tick k been answered, so that the sim may step physics on?

The sim opens tick k (publishes sim/clock k at t_k, after every mocap frame up to
t_k), then waits until:

- the radio manager acknowledged k (while its token gs/alive/radio is present):
  it does so once the tick's traffic, external poses included, is on air;
- every *expected* drone is named in a radio/ack TickAck for k: expected are the
  mission's drones whose swarm/alive/<id> token is present now and was already present
  when tick k was opened. A worker that declares a token while tick j is open
  is waited for from tick j + 1, the first tick it is sure to receive (it must
  subscribe to sim/clock and the states before it declares the token); a
  token that vanishes is no longer waited for at once. Drones are expected
  only while the radio manager's token gs/alive/radio is present (nobody else
  acknowledges them);
- the sequencer answered k on sequencer/ack, if its token gs/alive/sequencer is
  expected by the same rule;
- the radio acknowledged (TickAck.commands) at least as many radio/cmd tagged k
  as the sequencer said it issued for k, so that a takeoff is on air before the
  physics it belongs to is stepped.

The rule cannot deadlock: every wait is on a living token, and the process shell
adds a wall-clock timeout per tick (mission clock.tick_timeout_s) that reports
`missing()` (its log and a gs/events tick_timeout, which the run summary counts)
and goes on. A token for a drone the mission does not fly (another mission's
worker on the same network) is never waited for. Not thread-safe: the shell
calls it under its lock.
"""

from __future__ import annotations

from collections.abc import Iterable
from dataclasses import dataclass
from typing import Any

from groundstation.bus import keys
from groundstation.bus.payloads import TickAck

RADIO = "radio"
SEQUENCER = "sequencer"
_BEFORE_START = None


@dataclass(frozen=True)
class Missing:
    """Who has not answered the open tick: the radio, drones without a radio ack, the sequencer, radio commands."""

    drones: tuple[str, ...] = ()
    sequencer: bool = False
    commands: int = 0
    radio: bool = False

    def __bool__(self) -> bool:
        return bool(self.drones or self.sequencer or self.commands or self.radio)

    def describe(self) -> str:
        parts = []
        if self.drones:
            parts.append(f"{'the radio' if self.radio else 'radio acks'} for {', '.join(self.drones)}")
        elif self.radio:
            parts.append("the radio's ack")
        if self.sequencer:
            parts.append("the sequencer's ack")
        if self.commands:
            parts.append(f"{self.commands} radio command(s) the sequencer issued")
        return "; ".join(parts) or "nothing"

    def data(self) -> dict[str, Any]:
        """The fields as JSON-ready values (a tick_timeout event's data)."""
        return {"drones": list(self.drones), "sequencer": self.sequencer, "commands": self.commands,
                "radio": self.radio}


class TickBarrier:
    """Liveliness and acks in, `complete` / `missing()` out. drones: the mission's, the only ones waited for."""

    def __init__(self, drones: Iterable[str]) -> None:
        self.drones = frozenset(drones)
        self.tick: int | None = None  # the open tick; None before the first
        self._drones: dict[str, int | None] = {}  # live drone token -> tick open when it appeared (None: before start)
        self._processes: dict[str, int | None] = {}
        self._acked: set[str] = set()
        self._radio_acked = False
        self._sequencer_acked = False
        self._sequencer_commands = 0
        self._radio_commands = 0
        self.stale_acks = 0  # acks for a tick that is not open (late after a timeout)

    # -- inputs -------------------------------------------------------------------------------------
    def token(self, key: str, alive: bool) -> None:
        """A liveliness change on swarm/alive/<id> (of a mission drone) or gs/alive/<process>; others are ignored."""
        try:
            table, name = self._drones, keys.drone_of_alive(key)
        except ValueError:
            try:
                table, name = self._processes, keys.process_of(key)
            except ValueError:
                return
        if table is self._drones and name not in self.drones:
            return
        if alive:
            table.setdefault(name, self.tick)
        else:
            table.pop(name, None)

    def open(self, tick: int) -> None:
        """Tick `tick` is published: forget the answers to the previous one."""
        self.tick = tick
        self._acked = set()
        self._radio_acked = False
        self._sequencer_acked = False
        self._sequencer_commands = 0
        self._radio_commands = 0

    def ack(self, ack: TickAck) -> None:
        """A TickAck from radio/ack or sequencer/ack."""
        if ack.tick != self.tick:
            self.stale_acks += 1
            return
        if ack.source == RADIO:
            self._radio_acked = True
            self._acked.update(ack.drones)
            self._radio_commands += ack.commands
        elif ack.source == SEQUENCER:
            self._sequencer_acked = True
            self._sequencer_commands = max(self._sequencer_commands, ack.commands)

    # -- state --------------------------------------------------------------------------------------
    def _eligible(self, appeared: int | None) -> bool:
        return appeared is _BEFORE_START or (self.tick is not None and self.tick > appeared)

    def present(self, process: str) -> bool:
        """Whether gs/alive/<process> is held now."""
        return process in self._processes

    def waits_for_process(self, process: str) -> bool:
        return process in self._processes and self._eligible(self._processes[process])

    def expected_drones(self) -> frozenset[str]:
        """The drones whose radio ack the open tick needs."""
        if not self.waits_for_process(RADIO):
            return frozenset()
        return frozenset(d for d, appeared in self._drones.items() if self._eligible(appeared))

    def missing(self) -> Missing:
        drones = tuple(sorted(self.expected_drones() - self._acked))
        sequencer = self.waits_for_process(SEQUENCER) and not self._sequencer_acked
        radio = self.waits_for_process(RADIO) and not self._radio_acked
        commands = 0
        if self.waits_for_process(RADIO) and self._sequencer_acked:
            commands = max(0, self._sequencer_commands - self._radio_commands)
        return Missing(drones, sequencer, commands, radio)

    @property
    def complete(self) -> bool:
        return self.tick is not None and not self.missing()
