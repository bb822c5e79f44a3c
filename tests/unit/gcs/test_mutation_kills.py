"""Cases that kill surviving mutants of the pure cores (docs/testing.md: mutation testing).

Each test pins one behaviour a mutant of allocation, control, energy, metrics or statistics
changed without any other unit test noticing; expected values are worked out by hand.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from trisar_fleet.contract.energy import EnergyModel
from trisar_gcs.control.geometry import BoxArrays
from trisar_gcs.episode.fleet import FleetSnapshot
from trisar_gcs.episode.metrics import MetricsAccumulator

# ---- energy model (trisar_fleet/contract/energy.py) -------------------------------------------


@pytest.mark.parametrize("name", ["p_hover_pct_s", "c_drag", "c_mass"])
@pytest.mark.parametrize("value", [math.inf, math.nan, -1e-9])
def test_energy_coefficients_must_be_finite_and_not_negative(name: str, value: float) -> None:
    with pytest.raises(ValueError, match=rf"^energy {name} = .* must be finite and >= 0$"):
        EnergyModel(**{name: value})


@pytest.mark.parametrize("name", ["p_hover_pct_s", "c_drag", "c_mass"])
def test_a_zero_energy_coefficient_is_allowed(name: str) -> None:
    model = EnergyModel(**{name: 0.0})
    assert getattr(model, name) == 0.0
    assert model.drain_pct(0.0, 0.0, 1.0) == (0.0 if name == "p_hover_pct_s" else 0.28)


# ---- episode metrics (trisar_gcs/episode/metrics.py) ------------------------------------------


def _snap(pos: list[list[float]], battery: list[float], alive: list[bool]) -> FleetSnapshot:
    p = np.array(pos, dtype=float)
    zeros = np.zeros_like(p)
    return FleetSnapshot(0.0, p, zeros, zeros.copy(), np.array(battery), np.array(alive))


def test_the_step_a_vehicle_is_lost_counts_in_its_path_later_steps_do_not() -> None:
    acc = MetricsAccumulator(
        ("A", "B"),
        _snap([[0, 0, 0], [9, 0, 0]], [100, 100], [True] * 2),
        BoxArrays.from_corners([]),
        2.5,
    )
    acc.update(_snap([[3, 0, 0], [9, 4, 0]], [99, 98], [True, False]))  # B lost after 4 m
    acc.update(_snap([[3, 0, 0], [9, 4, 0]], [98, 98], [True, False]))  # B stays where lost
    acc.update(_snap([[3, 0, 0], [9, 4, 0]], [97, 98], [True, False]))
    m = acc.result()
    assert m.vehicles["B"].path_length_m == 4.0 and m.vehicles["A"].path_length_m == 3.0
    assert m.path_length_m == 7.0
    assert (m.vehicles["A"].alive, m.vehicles["B"].alive) == (True, False)
    assert (m.vehicles["A"].energy_pct, m.vehicles["B"].energy_pct) == (3.0, 2.0)
    assert m.vehicles["B"].final_battery_pct == 98.0


def test_without_obstacles_nothing_counts_as_an_obstacle_violation() -> None:
    start = _snap([[0, 0, 0], [50, 0, 0]], [100, 100], [True, True])
    acc = MetricsAccumulator(("A", "B"), start, BoxArrays.from_corners([]), 2.5)
    assert acc.update(start).drone_obstacle == 0
    assert acc.result().violations.drone_obstacle == 0 and not acc.result().had_violation
