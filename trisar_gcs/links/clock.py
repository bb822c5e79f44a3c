"""The ground station's two clocks: lockstep (the GCS owns sim time) and realtime (wall, 10 Hz).

Lockstep, per control step k (trisar_fleet.contract.simcontrol): the caller has sent each
vehicle its setpoint over MAVLink; `step` publishes ClockTick(k, t(k+1), {sysid: seq of that
setpoint}), then blocks on the fleet view until every vehicle published its state of tick k, or
lost its liveliness token (reported as lost), or the bound passed (ClockStalled naming who is
missing). Nothing here reads the wall clock except that bound, so a seed fixes the episode.

Realtime: `step` waits for the next wall deadline, every dt / speedup (10 Hz for real vehicles,
which run on their own clocks), and returns the latest states; a vehicle whose token went or
whose state is older than the bound counts as lost. It keeps the achieved periods (jitter).
"""

from __future__ import annotations

import logging
import time
from collections.abc import Callable, Iterable, Mapping
from dataclasses import dataclass
from typing import Protocol

from trisar_fleet.contract.simcontrol import ClockTick
from trisar_fleet.contract.telemetry import VehicleTelemetry
from trisar_gcs.errors import ClockStalled
from trisar_gcs.links.bus import FleetView, SimControl

logger = logging.getLogger(__name__)

DEFAULT_STALL_TIMEOUT_S = 3.0
RETICK_S = 0.5


@dataclass(frozen=True, slots=True)
class StepStates:
    """What one clock step returns: the states it brought, and vehicles lost (token gone)."""

    sim_time_s: float
    states: Mapping[int, VehicleTelemetry]
    lost_ids: frozenset[int]


class Clock(Protocol):
    """What the stack drives: one control step at a time."""

    lockstep: bool
    dt_s: float

    @property
    def sim_time_s(self) -> float:
        """Time of the fleet after the last step (s since the episode's reset)."""
        ...

    def step(
        self,
        setpoint_seqs: Mapping[int, int],
        ids: Iterable[int],
        meanwhile: Callable[[], None] | None = None,
    ) -> StepStates:
        """Advance one control step and return the vehicles' states after it.

        `meanwhile` is work that need not wait for the states: lockstep runs it once the tick is
        out, while the vehicles compute; realtime runs it first.
        """
        ...

    def restart(self) -> None:
        """Start counting sim time from zero again (after a fleet reset)."""
        ...


class LockstepClock:
    """The Zenoh lockstep clock; tick numbers keep growing across resets, sim time restarts."""

    lockstep = True

    def __init__(
        self,
        view: FleetView,
        control: SimControl,
        dt_s: float,
        stall_timeout_s: float = DEFAULT_STALL_TIMEOUT_S,
    ) -> None:
        if dt_s <= 0.0:
            raise ValueError(f"dt_s = {dt_s} must be > 0")
        self.dt_s = dt_s
        self._view = view
        self._control = control
        self._stall_timeout_s = stall_timeout_s
        self._tick = 0
        self._steps = 0

    @property
    def tick(self) -> int:
        """The number the next tick will carry."""
        return self._tick

    @property
    def sim_time_s(self) -> float:
        """Sim time reached by the last step."""
        return round(self._steps * self.dt_s, 9)

    def step(
        self,
        setpoint_seqs: Mapping[int, int],
        ids: Iterable[int],
        meanwhile: Callable[[], None] | None = None,
    ) -> StepStates:
        """Publish the tick, run `meanwhile`, wait for the states of the tick; raise ClockStalled
        past the bound.

        After ClockStalled the tick counts as done: the states that did arrive are in the view.
        """
        tick = self._tick
        wanted = tuple(ids)
        t_next = round((self._steps + 1) * self.dt_s, 9)
        self._control.tick(ClockTick(tick, t_next, dict(setpoint_seqs)))
        if meanwhile is not None:
            meanwhile()
        deadline = time.monotonic() + self._stall_timeout_s
        while True:
            wait_s = min(RETICK_S, deadline - time.monotonic())
            states, lost = self._view.wait_tick(tick, wanted, max(0.0, wait_s))
            missing = [v for v in wanted if v not in states and v not in lost]
            if not missing or time.monotonic() >= deadline:
                break
            # A tick can miss a drone whose subscription was still propagating: say it again,
            # naming setpoints only for the silent ones (the others just repeat their state).
            logger.debug("tick %d: no state yet from %s, re-publishing", tick, missing)
            seqs = {v: setpoint_seqs[v] for v in missing if v in setpoint_seqs}
            self._control.tick(ClockTick(tick, t_next, seqs))
        self._tick += 1
        self._steps += 1  # the tick is spent even if some vehicles did not answer it
        if missing:
            raise ClockStalled(tick, missing)
        return StepStates(t_next, states, lost)

    def restart(self) -> None:
        """Sim time back to zero; the next tick keeps counting up."""
        self._steps = 0


class RealtimeClock:
    """A 10 Hz wall-clock pacer over the fleet view (vehicles keep their own time)."""

    lockstep = False

    def __init__(
        self,
        view: FleetView,
        dt_s: float,
        stale_after_s: float = DEFAULT_STALL_TIMEOUT_S,
        speedup: float = 1.0,
    ) -> None:
        if dt_s <= 0.0 or speedup <= 0.0:
            raise ValueError(f"dt_s = {dt_s} and speedup = {speedup} must be > 0")
        self.dt_s = dt_s
        self.period_s = dt_s / speedup  # vehicles run `speedup` sim seconds per wall second
        self._view = view
        self._stale_after_s = stale_after_s
        self._start_s = time.monotonic()
        self._next_s = self._start_s + self.period_s
        self._last_s = self._start_s
        self._steps = 0
        self.periods_s: list[float] = []
        self._heard_at_s: dict[int, tuple[float, float]] = {}

    @property
    def sim_time_s(self) -> float:
        """Nominal time of the last step (steps x dt, like the lockstep clock)."""
        return round(self._steps * self.dt_s, 9)

    def step(
        self,
        setpoint_seqs: Mapping[int, int],
        ids: Iterable[int],
        meanwhile: Callable[[], None] | None = None,
    ) -> StepStates:
        """Run `meanwhile`, sleep to the next period boundary, then return the latest states."""
        del setpoint_seqs  # vehicles take setpoints as they come
        if meanwhile is not None:
            meanwhile()
        now = time.monotonic()
        if self._next_s > now:
            time.sleep(self._next_s - now)
            now = time.monotonic()
        elif now - self._next_s > self.period_s:  # overran a whole period: no burst to catch up
            self._next_s = now
        self.periods_s.append(now - self._last_s)
        self._last_s = now
        self._next_s += self.period_s
        self._steps += 1
        latest = self._view.latest()
        lost = set(self._view.lost_ids())
        wanted = tuple(ids)
        for vid in wanted:
            state = latest.get(vid)
            if state is None:
                continue
            heard = self._heard_at_s.get(vid)
            if heard is None or heard[0] != state.sim_time_s:
                self._heard_at_s[vid] = (state.sim_time_s, now)
            elif now - heard[1] > self._stale_after_s:
                lost.add(vid)
        return StepStates(self.sim_time_s, latest, frozenset(lost).intersection(wanted))

    def restart(self) -> None:
        """Start the nominal time again from zero."""
        self._steps = 0
        self._last_s = time.monotonic()
        self._next_s = self._last_s + self.period_s
        self.periods_s.clear()
