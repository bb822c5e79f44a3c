"""A vehicle reset to its start flies exactly like a freshly built one (a seed fixes the episode).

Regression: JSBSim's IC setters convert from the IC they overwrite, so re-using a start whose
latitude the last reset had already set rounded differently in the last bits, and a fleet reset
between episodes drifted apart from a fresh fleet on the same seed.
"""

from __future__ import annotations

import pytest

from tests.integration.vehicle.conftest import fly, take_off
from trisar_fleet.vehicle.types import VehicleState, VelocitySetpoint
from trisar_fleet.vehicle.vehicle import Vehicle

pytestmark = [pytest.mark.integration, pytest.mark.timeout(60)]

# The metropolis spawn ring (radius 4 m, five agents): the starts the study resets to.
RING_ENU_M = (
    (4.0, 0.0, 0.0),
    (1.2360679774997898, 3.804226065180614, 0.0),
    (-3.2360679774997894, 2.351141009169893, 0.0),
    (-3.2360679774997902, -2.351141009169892, 0.0),
    (1.236067977499789, -3.8042260651806146, 0.0),
)


def _flight(v: Vehicle) -> list[VehicleState]:
    states: list[VehicleState] = []
    take_off(v, alt_m=5.0, settle_s=3.0, each=states.append)
    fly(v, 2.0, VelocitySetpoint((1.5, -0.7, 0.3)), each=states.append)
    return states


@pytest.mark.parametrize("start", RING_ENU_M)
def test_reset_to_the_same_start_after_a_flight_flies_like_a_fresh_vehicle(
    start: tuple[float, float, float],
) -> None:
    with Vehicle(start_enu_m=start) as fresh:
        expected = _flight(fresh)
    with Vehicle(start_enu_m=start) as reused:
        _flight(reused)
        reused.reset(start)
        assert _flight(reused) == expected
        reused.reset((20.0, -7.0, 0.0))  # somewhere else in between changes nothing either
        reused.reset(start)
        assert _flight(reused) == expected


def test_inner_loop_gains_set_as_parameters_survive_a_reset() -> None:
    gains = {"ATT_P": 9.0, "RATE_RP_P": 0.2}
    with Vehicle(params=gains) as fresh:
        expected = _flight(fresh)
    with Vehicle(params=gains) as reused:
        _flight(reused)
        reused.reset((0.0, 0.0, 0.0))  # JSBSim's re-init restores the model's own gains
        assert _flight(reused) == expected
