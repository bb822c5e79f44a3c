"""Each failsafe fires on its trigger and does what its parameter says, on the real model."""

from __future__ import annotations

import math

import pytest

from tests.integration.vehicle.conftest import fly, take_off
from trisar_fleet.contract.personality import FlightMode
from trisar_fleet.vehicle.params import FailsafeAction
from trisar_fleet.vehicle.types import Accepted, Geofence, Severity, VehicleState, VelocitySetpoint
from trisar_fleet.vehicle.vehicle import Vehicle

pytestmark = [pytest.mark.integration, pytest.mark.timeout(60)]


def _texts(vehicle: Vehicle) -> list[str]:
    return [e.text for e in vehicle.events]


def test_guided_setpoint_timeout_brakes_and_holds(vehicle: Vehicle) -> None:
    take_off(vehicle)
    fly(vehicle, 5.0, VelocitySetpoint((0.0, 8.0, 0.0)))
    assert not any("no setpoint" in t for t in _texts(vehicle))
    last_sp_s = vehicle.sim_time_s
    states: list[VehicleState] = []
    fly(vehicle, 12.0, each=states.append)
    before = [s for s in states if s.sim_time_s - last_sp_s < 2.9]
    assert min(s.vel_enu_m_s[1] for s in before) > 7.0  # keeps the last setpoint meanwhile
    final = states[-1]
    assert math.hypot(*final.vel_enu_m_s) < 0.1
    assert final.mode is FlightMode.GUIDED and final.armed and not final.landed
    assert abs(final.pos_enu_m[2] - 10.0) < 0.5
    assert any("no setpoint for 3.0 s" in t for t in _texts(vehicle))


def test_gcs_loss_does_not_fire_before_any_gcs_was_heard(vehicle: Vehicle) -> None:
    vehicle.params.set("FS_GCS_ENABLE", FailsafeAction.RTL)
    take_off(vehicle)
    state = fly(vehicle, 20.0)
    assert state.mode is FlightMode.GUIDED


@pytest.mark.parametrize(
    ("action", "mode"),
    [(FailsafeAction.RTL, FlightMode.RTL), (FailsafeAction.LAND, FlightMode.LAND)],
)
def test_gcs_loss_after_timeout_does_its_action(
    vehicle: Vehicle, action: FailsafeAction, mode: FlightMode
) -> None:
    vehicle.params.set("FS_GCS_ENABLE", action)
    vehicle.gcs_heartbeat()
    take_off(vehicle, each=lambda _: vehicle.gcs_heartbeat())
    t_hb = vehicle.sim_time_s
    fly(vehicle, 4.9)
    assert vehicle.state().mode is FlightMode.GUIDED
    fly(vehicle, 0.3)
    assert vehicle.state().mode is mode
    events = vehicle.events
    assert any(e.severity is Severity.CRITICAL and "GCS lost" in e.text for e in events)
    assert vehicle.sim_time_s - t_hb <= 5.3


def test_gcs_loss_disabled_does_nothing(vehicle: Vehicle) -> None:
    vehicle.params.set("FS_GCS_ENABLE", FailsafeAction.NONE)
    vehicle.gcs_heartbeat()
    take_off(vehicle)
    assert fly(vehicle, 10.0).mode is FlightMode.GUIDED


def _modes_at_charge(v: Vehicle, seconds: float) -> tuple[dict[FlightMode, float], VehicleState]:
    mode_at: dict[FlightMode, float] = {}

    def watch(s: VehicleState) -> None:
        mode_at.setdefault(s.mode, s.battery_pct)

    return mode_at, fly(v, seconds, each=watch)


def test_low_battery_rtl() -> None:
    with Vehicle() as v:
        v.reset((0.0, 0.0, 0.0), battery_pct=27.0)
        take_off(v, settle_s=2.0)
        fly(v, 4.0, VelocitySetpoint((5.0, 0.0, 0.0)))
        mode_at, final = _modes_at_charge(v, 60.0)
        assert 19.0 <= mode_at[FlightMode.RTL] <= 20.0
        assert math.hypot(*final.pos_enu_m[:2]) <= 2.0
        assert final.landed and not final.armed


def test_critical_battery_land_where_it_is() -> None:
    with Vehicle(params={"BATT_FS_LOW_ACT": FailsafeAction.NONE}) as v:
        v.reset((0.0, 0.0, 0.0), battery_pct=26.0)
        take_off(v, settle_s=2.0)
        fly(v, 4.0, VelocitySetpoint((5.0, 0.0, 0.0)))
        mode_at, final = _modes_at_charge(v, 90.0)
        assert FlightMode.RTL not in mode_at
        assert 9.0 <= mode_at[FlightMode.LAND] <= 10.0
        assert final.pos_enu_m[0] > 15.0  # landed where it was, not at home
        assert final.landed and not final.armed


def test_geofence_breach_rtl_brings_it_back_inside() -> None:
    fence = Geofence((-20.0, -20.0, -1.0), (20.0, 20.0, 30.0))
    with Vehicle(geofence=fence) as v:
        take_off(v)
        states: list[VehicleState] = []
        fly(v, 8.0, VelocitySetpoint((6.0, 0.0, 0.0)), each=states.append, must_accept=False)
        assert v.state().mode is FlightMode.RTL
        final = fly(v, 40.0)
        assert max(s.pos_enu_m[0] for s in states) < 30.0  # never flew away
        assert math.hypot(*final.pos_enu_m[:2]) <= 2.0 and not final.armed


def test_geofence_ceiling_hold_stops_there() -> None:
    fence = Geofence((-100.0, -100.0, -1.0), (100.0, 100.0, 15.0))
    with Vehicle(params={"FENCE_ACTION": FailsafeAction.HOLD}, geofence=fence) as v:
        take_off(v)
        v.set_velocity(VelocitySetpoint((0.0, 0.0, 3.0)))
        states: list[VehicleState] = []
        for _ in range(80):
            if v.state().mode is FlightMode.GUIDED:
                v.set_velocity(VelocitySetpoint((0.0, 0.0, 3.0)))
            fly(v, 0.1, each=states.append)
        assert v.state().mode is FlightMode.HOLD
        assert max(s.pos_enu_m[2] for s in states) < 17.0
        assert abs(states[-1].vel_enu_m_s[2]) < 0.2
        assert 13.5 <= states[-1].pos_enu_m[2] <= 14.5  # held below the ceiling


def test_failsafe_on_the_ground_disarms_instead_of_flying(vehicle: Vehicle) -> None:
    vehicle.params.set("FS_GCS_ENABLE", FailsafeAction.RTL)
    vehicle.gcs_heartbeat()
    vehicle.params.set("DISARM_DELAY", 0)
    vehicle.advance_to(2.0)
    assert vehicle.arm() == Accepted()
    state = fly(vehicle, 6.0)
    assert not state.armed and state.landed and state.pos_enu_m[2] < 0.05
