"""Flights of the real JSBSim quadcopter under its autopilot, asserting the issue's figures."""

from __future__ import annotations

import math

import pytest

from tests.integration.vehicle.conftest import fly, take_off
from trisar_fleet.contract.personality import FlightMode
from trisar_fleet.vehicle.types import Accepted, Refused, VehicleState, VelocitySetpoint
from trisar_fleet.vehicle.vehicle import Vehicle

pytestmark = [pytest.mark.integration, pytest.mark.timeout(60)]
HOVER = VelocitySetpoint((0.0, 0.0, 0.0))


def test_takeoff_reaches_10_m_within_8_s_without_overshoot(vehicle: Vehicle) -> None:
    vehicle.advance_to(2.0)
    assert vehicle.set_mode(FlightMode.GUIDED) == Accepted()
    assert vehicle.arm() == Accepted()
    assert vehicle.takeoff(10.0) == Accepted()
    assert vehicle.state().mode is FlightMode.TAKEOFF
    states: list[VehicleState] = []
    fly(vehicle, 12.0, each=states.append)
    t0 = 2.0
    reached = next(s.sim_time_s - t0 for s in states if abs(s.pos_enu_m[2] - 10.0) <= 0.3)
    assert reached <= 8.0
    assert max(s.pos_enu_m[2] for s in states) <= 11.0
    assert states[-1].mode is FlightMode.GUIDED  # taken off from GUIDED: back to GUIDED
    assert not states[-1].landed


def test_takeoff_from_manual_ends_in_hold(vehicle: Vehicle) -> None:
    vehicle.advance_to(2.0)
    assert vehicle.arm() == Accepted()
    assert vehicle.takeoff(5.0) == Accepted()
    state = fly(vehicle, 8.0)
    assert state.mode is FlightMode.HOLD
    assert abs(state.pos_enu_m[2] - 5.0) < 0.3


def test_hover_30_s_at_10_m(vehicle: Vehicle) -> None:
    start = take_off(vehicle)
    states: list[VehicleState] = []
    fly(vehicle, 30.0, HOVER, each=states.append)
    alt_err = max(abs(s.pos_enu_m[2] - 10.0) for s in states)
    drift = max(math.dist(s.pos_enu_m[:2], start.pos_enu_m[:2]) for s in states)
    assert alt_err <= 0.3
    assert drift <= 0.5


def test_velocity_step_north_10_m_s(vehicle: Vehicle) -> None:
    take_off(vehicle)
    t0 = vehicle.sim_time_s
    states: list[VehicleState] = []
    fly(vehicle, 10.0, VelocitySetpoint((0.0, 10.0, 0.0)), each=states.append)
    t90 = next(s.sim_time_s - t0 for s in states if s.vel_enu_m_s[1] >= 9.0)
    assert t90 <= 3.0
    late = [s for s in states if s.sim_time_s - t0 >= 6.0]
    assert max(abs(s.vel_enu_m_s[1] - 10.0) for s in late) <= 0.3
    assert max(abs(s.vel_enu_m_s[0]) for s in late) <= 0.3
    assert max(abs(s.pos_enu_m[2] - 10.0) for s in states) <= 1.0


def test_15_m_s_is_reachable_with_tilt_margin(vehicle: Vehicle) -> None:
    take_off(vehicle)
    state = fly(vehicle, 12.0, VelocitySetpoint((15.0 / math.sqrt(2), 15.0 / math.sqrt(2), 0.0)))
    assert math.hypot(*state.vel_enu_m_s[:2]) >= 14.7
    tilt_deg = math.degrees(
        math.acos(math.cos(state.attitude_rpy_rad[0]) * math.cos(state.attitude_rpy_rad[1]))
    )
    assert tilt_deg < vehicle.params.get("ANGLE_MAX") - 5.0


def test_climb_at_5_m_s(vehicle: Vehicle) -> None:
    take_off(vehicle)
    state = fly(vehicle, 4.0, VelocitySetpoint((0.0, 0.0, 5.0)))
    assert state.vel_enu_m_s[2] >= 4.7


def test_position_hold_in_5_m_s_wind(vehicle: Vehicle) -> None:
    take_off(vehicle)
    assert vehicle.set_mode(FlightMode.HOLD) == Accepted()
    fly(vehicle, 2.0)
    hold = vehicle.state().pos_enu_m
    vehicle.set_wind((5.0, 0.0, 0.0))
    states: list[VehicleState] = []
    fly(vehicle, 20.0, each=states.append)
    assert max(math.dist(s.pos_enu_m, hold) for s in states) <= 1.0


def test_land_touches_down_softly_then_disarms(vehicle: Vehicle) -> None:
    take_off(vehicle)
    assert vehicle.land() == Accepted()
    touchdown_vz: list[float] = []

    def watch(s: VehicleState) -> None:
        if not touchdown_vz and vehicle.fdm_sample().height_agl_m <= 0.02:
            touchdown_vz.append(s.vel_enu_m_s[2])

    state = fly(vehicle, 25.0, each=watch)
    assert touchdown_vz and abs(touchdown_vz[0]) <= 1.0
    assert state.landed and not state.armed


def test_rtl_returns_home_and_lands(vehicle: Vehicle) -> None:
    take_off(vehicle)
    fly(vehicle, 8.0, VelocitySetpoint((6.0, 4.0, 0.0)))
    assert math.hypot(*vehicle.state().pos_enu_m[:2]) > 40.0
    assert vehicle.rtl() == Accepted()
    state = fly(vehicle, 60.0)
    assert math.dist(state.pos_enu_m[:2], state.home_enu_m[:2]) <= 2.0
    assert state.landed and not state.armed


def test_hold_to_guided_in_the_air_follows_setpoints(vehicle: Vehicle) -> None:
    vehicle.advance_to(2.0)
    assert vehicle.arm() == Accepted()
    assert vehicle.takeoff(8.0) == Accepted()
    assert fly(vehicle, 8.0).mode is FlightMode.HOLD
    assert isinstance(vehicle.set_velocity(VelocitySetpoint((2.0, 0.0, 0.0))), Refused)
    assert vehicle.set_mode(FlightMode.GUIDED) == Accepted()
    state = fly(vehicle, 5.0, VelocitySetpoint((2.0, 0.0, 0.0)))
    assert abs(state.vel_enu_m_s[0] - 2.0) < 0.1 and abs(state.pos_enu_m[2] - 8.0) < 0.3
