"""The metrics of one episode, accumulated step by step from fleet snapshots.

steps; fleet path length (sum over vehicles of the distance between successive control steps);
energy (sum over vehicles of battery at the measured start minus final battery: with a start
phase that costs nothing this is the paper's sum of 100 - final battery); violation-steps: every
unordered live pair strictly closer than d_safe counts one per step (drone-drone), and every
(live vehicle, obstacle) with the vehicle inside the obstacle's box inflated by d_safe counts one
per step (drone-obstacle), kept apart. Pure: numpy only.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from trisar_gcs.control.geometry import BoxArrays, box_pairs, close_pairs, norms
from trisar_gcs.episode.fleet import FleetSnapshot


@dataclass(frozen=True, slots=True)
class Violations:
    """Violation-steps of one episode, drone-drone and drone-obstacle apart."""

    drone_drone: int
    drone_obstacle: int

    @property
    def total(self) -> int:
        """Both kinds together (the paper's statistics combine them)."""
        return self.drone_drone + self.drone_obstacle


@dataclass(frozen=True, slots=True)
class VehicleMetrics:
    """One vehicle's share of the episode."""

    path_length_m: float
    energy_pct: float
    final_battery_pct: float
    alive: bool


@dataclass(frozen=True, slots=True)
class EpisodeMetrics:
    """The fleet figures of one episode (see the module docstring for definitions)."""

    steps: int
    path_length_m: float
    energy_pct: float
    violations: Violations
    vehicles: dict[str, VehicleMetrics]

    @property
    def had_violation(self) -> bool:
        """True when the episode counts towards 'episodes with >= 1 violation'."""
        return self.violations.total > 0


class MetricsAccumulator:
    """Fold snapshots into the episode metrics; one `update` per control step."""

    def __init__(
        self, vehicle_ids: tuple[str, ...], start: FleetSnapshot, boxes: BoxArrays, d_safe_m: float
    ) -> None:
        """Start from the snapshot at the beginning of the measured episode."""
        self._ids = vehicle_ids
        self._boxes = boxes
        self._d_safe = d_safe_m
        self._start_battery = start.battery_pct.copy()
        self._last = start
        self._path = np.zeros(start.count)
        self._steps = 0
        self._dd = 0
        self._do = 0

    def update(self, snap: FleetSnapshot) -> Violations:
        """Add one control step ending in `snap`; return that step's violation counts."""
        moved = snap.alive | self._last.alive
        self._path += np.where(moved, norms(snap.pos_enu_m - self._last.pos_enu_m), 0.0)
        live = snap.pos_enu_m[snap.alive] if not snap.alive.all() else snap.pos_enu_m
        dd = int(close_pairs(live, self._d_safe)[0].size)
        do = int(box_pairs(live, self._boxes, self._d_safe)[0].size) if self._boxes.count else 0
        self._dd += dd
        self._do += do
        self._steps += 1
        self._last = snap
        return Violations(dd, do)

    @property
    def steps(self) -> int:
        """Control steps folded in so far."""
        return self._steps

    def result(self) -> EpisodeMetrics:
        """Return the metrics so far (the last snapshot gives the final batteries)."""
        final = self._last.battery_pct
        energy = self._start_battery - final
        vehicles = {
            vid: VehicleMetrics(
                float(self._path[i]), float(energy[i]), float(final[i]), bool(self._last.alive[i])
            )
            for i, vid in enumerate(self._ids)
        }
        return EpisodeMetrics(
            self._steps,
            float(self._path.sum()),
            float(energy.sum()),
            Violations(self._dd, self._do),
            vehicles,
        )
