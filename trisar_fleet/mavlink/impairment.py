"""A lossy, slow radio between the vehicle and its ground station, one direction at a time.

Pure (no sockets, no pymavlink): `ImpairedPipe.push(datagram, stream, now_s)` takes a datagram
as it would enter the radio, `release(now_s)` hands back those whose time has come. A datagram
is lost with probability `loss`; a kept one waits for the line (a `baud` cap sends 10 bits per
byte, as a serial telemetry radio at 57,600 baud does, and a backlog of more than
`MAX_BACKLOG_S` overflows, dropping the datagram), then for `latency_s` plus a jitter drawn
uniformly in [-jitter_s, +jitter_s] (never below zero); datagrams leave in the order they came,
as over one radio. `now_s` is whatever clock the caller runs on: wall seconds in realtime, sim
seconds in lockstep. Each stream (a message id) draws from its own generator seeded from (seed,
direction, stream), so the fate of a lockstep episode's setpoints does not depend on how many
wall-clock heartbeats happened to pass in between: the same seed gives the same losses.
A datagram pushed with `wall_s` may also be released once its delay has passed on that clock:
in lockstep everything but the setpoints travels so while sim time stands still (before the
first tick, while the ground station waits on a command), and may then overtake a setpoint.
"""

from __future__ import annotations

import random
from collections import deque
from dataclasses import dataclass, field

from trisar_fleet.contract.link_impairment import LinkImpairment

BITS_PER_BYTE_ON_A_UART = 10  # 8N1: start bit, 8 data bits, stop bit
MAX_BACKLOG_S = 2.0


@dataclass(slots=True)
class PipeCounters:
    """What one direction did: datagrams offered, lost, overflowed and delivered."""

    offered: int = 0
    lost: int = 0
    overflow: int = 0
    delivered: int = 0


@dataclass(slots=True)
class _InFlight:
    due_s: float
    data: bytes
    wall_due_s: float = float("inf")


@dataclass(slots=True)
class ImpairedPipe:
    """One direction of the radio (see the module docstring)."""

    impairment: LinkImpairment
    seed: int
    direction: str
    counters: PipeCounters = field(default_factory=PipeCounters)
    _queue: deque[_InFlight] = field(default_factory=deque)
    _rngs: dict[int, random.Random] = field(default_factory=dict)
    _line_free_s: float = -float("inf")
    _last_due_s: float = -float("inf")

    def _rng(self, stream: int) -> random.Random:
        rng = self._rngs.get(stream)
        if rng is None:
            rng = self._rngs[stream] = random.Random(f"{self.seed}/{self.direction}/{stream}")
        return rng

    def push(self, data: bytes, stream: int, now_s: float, wall_s: float | None = None) -> None:
        """Offer one datagram to the radio at now_s; it is lost, overflows or is queued."""
        imp = self.impairment
        self.counters.offered += 1
        rng = self._rng(stream)
        lost = rng.random() < imp.loss
        jitter = rng.uniform(-imp.jitter_s, imp.jitter_s) if imp.jitter_s else 0.0
        if lost:
            self.counters.lost += 1
            return
        start_s = max(now_s, self._line_free_s)
        if imp.baud:
            if start_s - now_s > MAX_BACKLOG_S:
                self.counters.overflow += 1
                return
            self._line_free_s = start_s + len(data) * BITS_PER_BYTE_ON_A_UART / imp.baud
            start_s = self._line_free_s
        due_s = max(start_s + max(0.0, imp.latency_s + jitter), self._last_due_s)
        self._last_due_s = due_s
        wall_due_s = float("inf") if wall_s is None else wall_s + (due_s - now_s)
        self._queue.append(_InFlight(due_s, data, wall_due_s))

    def release(self, now_s: float, wall_s: float = -float("inf")) -> list[bytes]:
        """Return the datagrams due by now_s (or by wall_s, if pushed with one), in order."""
        queue = self._queue
        if not queue or (queue[0].due_s > now_s and min(i.wall_due_s for i in queue) > wall_s):
            return []
        out: list[bytes] = []
        keep: deque[_InFlight] = deque()
        for item in queue:
            if item.due_s <= now_s or item.wall_due_s <= wall_s:
                out.append(item.data)
            else:
                keep.append(item)
        self._queue = keep
        self.counters.delivered += len(out)
        return out

    def restart(self) -> None:
        """Start over from the seed after a sim reset moved the clock back; keep what waits.

        So an episode after a reset meets the same losses and jitter as a fresh fleet's first.
        """
        self._rngs.clear()
        self._line_free_s = -float("inf")
        self._last_due_s = -float("inf")
        for item in self._queue:
            item.due_s = -float("inf")
