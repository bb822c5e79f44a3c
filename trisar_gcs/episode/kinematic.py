"""The point-mass fleet: each commanded velocity is applied directly, p += v dt.

This is what the paper's Gazebo setup did (it teleported models to positions Python computed).
Acceleration is the finite difference a = (v_k - v_(k-1)) / dt, and the battery drains by the
contract's `EnergyModel.drain_pct` from |v| and |a|. A vehicle dies when its battery is empty or
at a scheduled step (`failures`, for tests and failure studies). Pure: numpy only.
"""

from __future__ import annotations

import contextlib
import logging
from collections.abc import Callable, Iterator, Mapping, Sequence
from typing import TYPE_CHECKING, Any

import numpy as np

from trisar_fleet.contract.closing import Closing
from trisar_fleet.contract.energy import EnergyModel
from trisar_gcs.episode.fleet import FleetSnapshot

if TYPE_CHECKING:
    from trisar_gcs.mission.scenario import Scenario

logger = logging.getLogger(__name__)

FULL_BATTERY_PCT = 100.0


class KinematicFleet(Closing):
    """N point masses under velocity control; implements `episode.fleet.Fleet`."""

    def __init__(
        self,
        vehicle_ids: Sequence[str],
        initial_enu_m: np.ndarray,
        dt_s: float,
        energy: EnergyModel,
        *,
        failures: Mapping[str, int] | None = None,
    ) -> None:
        """Build the fleet at initial_enu_m (N, 3), at rest, batteries full.

        Args:
            vehicle_ids: agent ids in vehicle order.
            initial_enu_m: (N, 3) positions before the start phase.
            dt_s: the control period each `step` advances.
            energy: the drain model.
            failures: vehicle id -> measured step (1-based) at whose end it is lost.
        """
        self._ids = tuple(vehicle_ids)
        n = len(self._ids)
        self._pos = np.array(initial_enu_m, dtype=float).reshape(n, 3)
        if dt_s <= 0:
            raise ValueError(f"dt_s = {dt_s} must be > 0")
        unknown = set(failures or {}) - set(self._ids)
        if unknown:
            raise ValueError(f"failures name unknown vehicles {sorted(unknown)}")
        self._dt = dt_s
        self._energy = energy
        self._fail_step = {self._ids.index(v): k for v, k in (failures or {}).items()}
        self._vel = np.zeros((n, 3))
        self._acc = np.zeros((n, 3))
        self._cmd = np.zeros((n, 3))
        self._battery = np.full(n, FULL_BATTERY_PCT)
        self._alive = np.ones(n, dtype=bool)
        self._time_s = 0.0
        self._steps = 0

    @classmethod
    def for_scenario(
        cls, scenario: Scenario, *, failures: Mapping[str, int] | None = None
    ) -> KinematicFleet:
        """Build the scenario's fleet at its spawn positions with its dt and energy model."""
        return cls(
            [a.agent_id for a in scenario.agents],
            np.array([a.spawn_enu_m for a in scenario.agents], dtype=float),
            scenario.thresholds.dt_s,
            scenario.energy,
            failures=failures,
        )

    @property
    def vehicle_ids(self) -> tuple[str, ...]:
        """Agent ids in vehicle order."""
        return self._ids

    def snapshot(self) -> FleetSnapshot:
        """Return copies of the current states."""
        return FleetSnapshot(
            self._time_s,
            self._pos.copy(),
            self._vel.copy(),
            self._acc.copy(),
            self._battery.copy(),
            self._alive.copy(),
        )

    def bring_to_start(self, start_enu_m: np.ndarray) -> FleetSnapshot:
        """Place every vehicle at its start, at rest; costs no time and no battery."""
        self._pos = np.array(start_enu_m, dtype=float).reshape(self._pos.shape)
        self._vel[:] = 0.0
        self._cmd[:] = 0.0
        return self.snapshot()

    def send_setpoints(self, vel_enu_m_s: np.ndarray) -> None:
        """Hold the commands (N, 3) for the next step; dead rows are ignored."""
        if np.shape(vel_enu_m_s) != self._cmd.shape:
            raise ValueError(
                f"setpoints have shape {np.shape(vel_enu_m_s)}, need {self._cmd.shape}"
            )
        self._cmd = np.where(self._alive[:, None], vel_enu_m_s, 0.0)

    def step(self, meanwhile: Callable[[], None] | None = None) -> FleetSnapshot:
        """Run `meanwhile`, then apply the commands for one dt: p += v dt, a = dv / dt, drain
        the battery."""
        if meanwhile is not None:
            meanwhile()
        vel = self._cmd
        self._acc = (vel - self._vel) / self._dt
        self._vel = vel
        self._pos = self._pos + vel * self._dt
        speed = np.sqrt(np.vecdot(vel, vel))
        accel = np.sqrt(np.vecdot(self._acc, self._acc))
        drain = self._energy.drain_pct(speed, accel, self._dt)  # type: ignore[arg-type]
        self._battery = np.where(self._alive, np.maximum(0.0, self._battery - drain), self._battery)
        self._steps += 1
        self._time_s = self._steps * self._dt  # no drift from summing dt
        self._lose(self._alive & (self._battery <= 0.0), "battery empty")
        for i, k in self._fail_step.items():
            if k == self._steps and self._alive[i]:
                self._lose(np.arange(len(self._ids)) == i, "scheduled failure")
        return self.snapshot()

    def _lose(self, mask: np.ndarray, why: str) -> None:
        for i in np.flatnonzero(mask):
            logger.warning("vehicle %s lost at t = %.1f s: %s", self._ids[i], self._time_s, why)
        self._alive = self._alive & ~mask
        self._vel = np.where(self._alive[:, None], self._vel, 0.0)
        self._cmd = np.where(self._alive[:, None], self._cmd, 0.0)

    def finish(self) -> None:
        """Stop every vehicle where it is."""
        self._cmd[:] = 0.0
        self._vel[:] = 0.0

    def record_info(self) -> dict[str, Any]:
        """Nothing to add: a point mass has no clock, autopilot or start phase to report."""
        return {}

    def close(self) -> None:
        """Nothing to release; present so every fleet is closed the same way."""


class KinematicFleets:
    """A study worker's fleets: a fresh point-mass fleet per episode, at the spawn ring."""

    def __init__(self, scenario: Scenario) -> None:
        self._scenario = scenario

    @contextlib.contextmanager
    def episode_fleet(self) -> Iterator[KinematicFleet]:
        """Yield a new KinematicFleet of the scenario's agents."""
        with KinematicFleet.for_scenario(self._scenario) as fleet:
            yield fleet

    def discard(self) -> None:
        """Nothing to drop: every episode has its own fleet."""

    def close(self) -> None:
        """Nothing outlives an episode."""
