"""Heading control, rooftop spawns, a vehicle resting in wind, reset, determinism."""

from __future__ import annotations

import math

import pytest

from tests.integration.vehicle.conftest import fly, take_off
from trisar_fleet.contract.frames import wrap_pi, yaw_ned_to_enu
from trisar_fleet.contract.personality import FlightMode
from trisar_fleet.vehicle.types import Accepted, VelocitySetpoint
from trisar_fleet.vehicle.vehicle import Vehicle

pytestmark = [pytest.mark.integration, pytest.mark.timeout(60)]


def _yaw_enu(v: Vehicle) -> float:
    return yaw_ned_to_enu(v.state().attitude_rpy_rad[2])


def test_yaw_setpoint_and_yaw_rate(vehicle: Vehicle) -> None:
    take_off(vehicle)
    assert abs(wrap_pi(_yaw_enu(vehicle) - math.pi / 2)) < 0.02  # heading held since arming
    fly(vehicle, 4.0, VelocitySetpoint((0.0, 0.0, 0.0), yaw_enu_rad=0.0))
    assert abs(wrap_pi(_yaw_enu(vehicle))) < 0.03
    start = _yaw_enu(vehicle)
    fly(vehicle, 2.0, VelocitySetpoint((0.0, 0.0, 0.0), yaw_rate_rad_s=0.5))
    turned = wrap_pi(_yaw_enu(vehicle) - start)
    assert 0.8 <= turned <= 1.05  # CCW in ENU, about 0.5 rad/s for 2 s
    state = fly(vehicle, 2.0, VelocitySetpoint((0.0, 0.0, 0.0)))
    assert abs(state.body_rates_rad_s[2]) < 0.05  # no yaw input: holds the heading
    assert abs(state.pos_enu_m[2] - 10.0) < 0.3


def test_rooftop_spawn_heights_are_local_and_takeoff_is_relative_to_home() -> None:
    with Vehicle(start_enu_m=(30.0, -40.0, 20.0)) as v:
        s = v.state()
        assert math.dist(s.pos_enu_m, (30.0, -40.0, 20.0)) < 0.01 and s.landed
        take_off(v, 5.0)
        assert abs(v.state().pos_enu_m[2] - 25.0) < 0.3
        assert v.land() == Accepted()
        final = fly(v, 30.0)
        assert final.landed and not final.armed and abs(final.pos_enu_m[2] - 20.0) < 0.05


def test_resting_on_the_ground_in_wind_does_not_slide(vehicle: Vehicle) -> None:
    vehicle.set_wind((8.0, -3.0, 0.0))
    state = fly(vehicle, 10.0)
    assert math.dist(state.pos_enu_m, (0.0, 0.0, 0.0)) < 0.05 and state.landed


def test_reset_mid_flight_puts_it_on_the_ground_disarmed_at_time_zero(vehicle: Vehicle) -> None:
    take_off(vehicle)
    vehicle.reset((5.0, 5.0, 0.0), yaw_enu_rad=0.3, battery_pct=80.0)
    s = vehicle.state()
    assert vehicle.sim_time_s == 0.0 and s.sim_time_s == 0.0
    assert (s.mode, s.armed, s.landed, s.battery_pct) == (FlightMode.MANUAL, False, True, 80.0)
    assert math.dist(s.pos_enu_m, (5.0, 5.0, 0.0)) < 0.01 and s.home_enu_m == s.pos_enu_m
    assert abs(wrap_pi(yaw_ned_to_enu(s.attitude_rpy_rad[2]) - 0.3)) < 1e-6
    assert fly(vehicle, 3.0).pos_enu_m == pytest.approx((5.0, 5.0, 0.0), abs=0.01)


def test_same_inputs_give_identical_flights() -> None:
    runs = []
    for _ in range(2):
        with Vehicle() as v:
            take_off(v, settle_s=1.0)
            runs.append(fly(v, 3.0, VelocitySetpoint((2.0, -1.0, 0.5))))
    assert runs[0] == runs[1]
