"""Violation counting on a crafted close pass, path length and energy of the accumulator."""

from __future__ import annotations

import numpy as np
import pytest

from trisar_gcs.control.geometry import BoxArrays
from trisar_gcs.episode.fleet import FleetSnapshot
from trisar_gcs.episode.metrics import MetricsAccumulator

IDS = ("A", "B", "C")
BOX = BoxArrays.from_corners([((100.0, 0.0, 0.0), (110.0, 10.0, 15.0))])


def _snap(
    pos: list[list[float]], battery: list[float], alive: list[bool] | None = None
) -> FleetSnapshot:
    p = np.array(pos, dtype=float)
    return FleetSnapshot(
        0.0,
        p,
        np.zeros_like(p),
        np.zeros_like(p),
        np.array(battery, dtype=float),
        np.array(alive if alive is not None else [True] * len(pos)),
    )


def test_a_head_on_close_pass_counts_one_violation_per_step_below_d_safe() -> None:
    # A and B approach along x and separate; C sits far away. Separations per step:
    gaps = [6.0, 4.0, 2.4, 1.0, 2.4, 2.5, 4.0]  # < 2.5 at steps 3, 4, 5 -> 3 violation-steps
    start = _snap([[0, 0, 10], [8, 0, 10], [50, 50, 10]], [100, 100, 100])
    acc = MetricsAccumulator(IDS, start, BOX, 2.5)
    per_step = []
    for k, gap in enumerate(gaps):
        battery = 100.0 - (k + 1)
        per_step.append(acc.update(_snap([[0, 0, 10], [gap, 0, 10], [50, 50, 10]], [battery] * 3)))
    assert [v.drone_drone for v in per_step] == [0, 0, 1, 1, 1, 0, 0]
    m = acc.result()
    assert m.violations.drone_drone == 3 and m.violations.drone_obstacle == 0
    assert m.had_violation and m.steps == 7
    assert m.vehicles["B"].path_length_m == pytest.approx(2 + 2 + 1.6 + 1.4 + 1.4 + 0.1 + 1.5)
    assert m.path_length_m == pytest.approx(m.vehicles["B"].path_length_m)
    assert m.energy_pct == pytest.approx(3 * 7.0)
    assert m.vehicles["C"].final_battery_pct == pytest.approx(93.0)


def test_every_close_pair_counts_and_lost_vehicles_do_not() -> None:
    start = _snap([[0, 0, 0], [1, 0, 0], [0, 1, 0]], [100] * 3)
    acc = MetricsAccumulator(IDS, start, BOX, 2.5)
    assert acc.update(start).drone_drone == 3  # all three pairs
    assert (
        acc.update(
            _snap([[0, 0, 0], [1, 0, 0], [0, 1, 0]], [100] * 3, [True, True, False])
        ).drone_drone
        == 1
    )


def test_obstacle_violations_use_the_box_inflated_by_d_safe() -> None:
    start = _snap([[97.0, 5.0, 5.0], [0, 0, 0], [0, 0, 40]], [100] * 3)
    acc = MetricsAccumulator(IDS, start, BOX, 2.5)
    inside_margin = acc.update(_snap([[98.0, 5.0, 5.0], [0, 0, 0], [0, 20, 0]], [100] * 3))
    above_roof = acc.update(_snap([[105.0, 5.0, 17.6], [0, 0, 0], [0, 20, 0]], [100] * 3))
    on_roof_margin = acc.update(_snap([[105.0, 5.0, 17.4], [0, 0, 0], [0, 20, 0]], [100] * 3))
    assert (
        inside_margin.drone_obstacle,
        above_roof.drone_obstacle,
        on_roof_margin.drone_obstacle,
    ) == (1, 0, 1)
    m = acc.result()
    assert m.violations.drone_obstacle == 2 and m.violations.drone_drone == 0 and m.had_violation
