"""Battery drain of the kinematic fleet against the paper's formula, and battery-empty losses."""

from __future__ import annotations

import numpy as np
import pytest

from trisar_fleet.contract.energy import EnergyModel
from trisar_gcs.episode.kinematic import KinematicFleet

DT = 0.1


def _fleet(**kw: object) -> KinematicFleet:
    return KinematicFleet(["A", "B"], np.zeros((2, 3)), DT, EnergyModel(), **kw)  # type: ignore[arg-type]


def test_drain_follows_the_formula_with_finite_difference_acceleration() -> None:
    fleet = _fleet()
    fleet.send_setpoints(np.array([[3.0, 4.0, 0.0], [0.0, 0.0, 0.0]]))
    first = fleet.step()
    # From rest to 5 m/s in one step: |a| = 50 m/s^2.
    expected_a = (0.28 + 7e-5 * 5.0**3 + 0.05 * 50.0) * DT
    assert first.battery_pct[0] == pytest.approx(100.0 - expected_a, abs=1e-12)
    assert first.battery_pct[1] == pytest.approx(100.0 - 0.28 * DT, abs=1e-12)
    np.testing.assert_allclose(first.accel_enu_m_s2[0], [30.0, 40.0, 0.0])
    np.testing.assert_allclose(first.pos_enu_m[0], [0.3, 0.4, 0.0])
    second = fleet.step()  # same command: |a| = 0
    expected_b = (0.28 + 7e-5 * 125.0) * DT
    assert first.battery_pct[0] - second.battery_pct[0] == pytest.approx(expected_b, abs=1e-12)
    assert second.sim_time_s == pytest.approx(2 * DT)


def test_an_empty_battery_loses_the_vehicle_and_it_stops() -> None:
    fleet = _fleet()
    fleet._battery[0] = 0.01  # one hover step drains 0.028
    fleet.send_setpoints(np.array([[1.0, 0.0, 0.0], [1.0, 0.0, 0.0]]))
    snap = fleet.step()
    assert snap.battery_pct[0] == 0.0 and not snap.alive[0] and snap.alive[1]
    fleet.send_setpoints(np.array([[1.0, 0.0, 0.0], [1.0, 0.0, 0.0]]))
    later = fleet.step()
    np.testing.assert_array_equal(later.pos_enu_m[0], snap.pos_enu_m[0])
    assert later.battery_pct[0] == 0.0 and later.pos_enu_m[1, 0] > snap.pos_enu_m[1, 0]


def test_a_scheduled_failure_loses_the_vehicle_at_that_step() -> None:
    fleet = _fleet(failures={"B": 2})
    alive = [bool(fleet.step().alive[1]) for _ in range(3)]
    assert alive == [True, False, False]
    with pytest.raises(ValueError, match="unknown vehicles"):
        _fleet(failures={"Z": 1})


def test_snapshots_are_read_only_copies() -> None:
    fleet = _fleet()
    snap = fleet.snapshot()
    with pytest.raises(ValueError):
        snap.pos_enu_m[0, 0] = 5.0
    fleet.send_setpoints(np.ones((2, 3)))
    fleet.step()
    assert snap.pos_enu_m[0, 0] == 0.0


def test_setpoints_of_the_wrong_shape_are_refused_and_time_does_not_drift() -> None:
    fleet = _fleet()
    with pytest.raises(ValueError, match="shape"):
        fleet.send_setpoints(np.zeros((3, 3)))
    for _ in range(1000):
        snap = fleet.step()
    assert snap.sim_time_s == 100.0
