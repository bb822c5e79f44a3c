"""The stick-flown modes on the real JSBSim vehicle, in process (docs/manual-flight.md).

Each test flies one vehicle (facing north) from RC overrides re-sent at 10 Hz: STABILIZE's
throttle, ALT_HOLD's lean with the altitude held, POSHOLD's brake, the throttle-low descent and
landing of ALT_HOLD, ArduCopter's radio failsafe by FS_THR_VALUE and FS_THR_ENABLE, PX4's
manual-control loss by NAV_RCL_ACT, and arming and disarming by stick gesture.
"""

from __future__ import annotations

import math

from tests.integration.vehicle.conftest import STEP_S, take_off
from trisar_fleet.contract.personality import FlightMode, Personality
from trisar_fleet.vehicle.types import Accepted, VehicleState
from trisar_fleet.vehicle.vehicle import Vehicle

CENTRED = [1500, 1500, 1500, 1500]


def _sticks(vehicle: Vehicle, channels: list[int], seconds: float) -> VehicleState:
    """Hold the sticks for `seconds`, re-sending the override every 0.1 s."""
    t_end = vehicle.sim_time_s + seconds
    while vehicle.sim_time_s < t_end - 1e-9:
        vehicle.rc_override(channels)
        vehicle.advance_to(vehicle.sim_time_s + STEP_S)
    return vehicle.state()


def _airborne_in(vehicle: Vehicle, mode: FlightMode) -> VehicleState:
    take_off(vehicle)
    _sticks(vehicle, CENTRED, 0.5)
    assert vehicle.set_mode(mode) == Accepted()
    return _sticks(vehicle, CENTRED, 3.0)


def test_stabilize_throttle_is_thrust_and_the_roll_stick_leans(vehicle: Vehicle) -> None:
    start = _airborne_in(vehicle, FlightMode.MANUAL)
    up = _sticks(vehicle, [1500, 1500, 1800, 1500], 2.0)
    assert up.vel_enu_m_s[2] > 1.0  # above mid stick: more than hover thrust
    lean = _sticks(vehicle, [1800, 1500, 1500, 1500], 1.0)
    assert math.degrees(lean.attitude_rpy_rad[0]) > 10.0  # roll right
    assert start.mode is FlightMode.MANUAL and lean.armed


def test_alt_hold_leans_and_holds_the_altitude(vehicle: Vehicle) -> None:
    start = _airborne_in(vehicle, FlightMode.ALT_HOLD)
    moved = _sticks(vehicle, [1500, 1300, 1500, 1500], 3.0)  # pitch forward, facing north
    assert moved.pos_enu_m[1] - start.pos_enu_m[1] > 3.0
    assert abs(moved.pos_enu_m[2] - start.pos_enu_m[2]) < 0.5
    down = _sticks(vehicle, [1500, 1500, 1000, 1500], 12.0)  # throttle low: down and land
    assert down.landed and down.armed


def test_the_throttle_takes_off_in_alt_hold_and_holds_at_mid_stick(vehicle: Vehicle) -> None:
    vehicle.advance_to(vehicle.params.get("ARM_SETTLE_S"))
    assert vehicle.set_mode(FlightMode.ALT_HOLD) == Accepted()
    _sticks(vehicle, [1500, 1500, 1000, 1500], 0.5)
    assert vehicle.arm() == Accepted()
    idle = _sticks(vehicle, [1500, 1500, 1500, 1500], 2.0)  # mid stick: no climb demand
    assert idle.landed and idle.armed
    climbed = _sticks(vehicle, [1500, 1500, 1900, 1500], 3.0)
    assert not climbed.landed and climbed.pos_enu_m[2] > 3.0
    _sticks(vehicle, CENTRED, 2.0)
    a = _sticks(vehicle, CENTRED, 0.1)
    b = _sticks(vehicle, CENTRED, 3.0)
    assert abs(b.pos_enu_m[2] - a.pos_enu_m[2]) < 0.3


def test_poshold_brakes_and_holds_when_the_sticks_centre(vehicle: Vehicle) -> None:
    _airborne_in(vehicle, FlightMode.POSHOLD)
    _sticks(vehicle, [1700, 1500, 1500, 1500], 2.0)  # roll right: east
    braked = _sticks(vehicle, CENTRED, 4.0)
    held = _sticks(vehicle, CENTRED, 3.0)
    assert braked.pos_enu_m[0] > 1.0
    assert math.dist(held.pos_enu_m[:2], braked.pos_enu_m[:2]) < 0.3


def test_throttle_below_fs_thr_value_is_a_radio_failsafe(vehicle: Vehicle) -> None:
    _airborne_in(vehicle, FlightMode.POSCTL)
    vehicle.params.set("FS_THR_ENABLE", 3)  # land
    state = _sticks(vehicle, [1500, 1500, 900, 1500], 0.5)
    assert state.mode is FlightMode.LAND
    assert any("Radio failsafe: throttle 900" in e.text for e in vehicle.events)


def test_the_radio_failsafe_fires_in_guided_too(vehicle: Vehicle) -> None:
    take_off(vehicle)
    vehicle.params.set("FS_THR_ENABLE", 2)  # RTL, except that AUTO goes on
    vehicle.params.set("SIM_RC_FAIL", 2)  # the transmitter's throttle falls to 950
    vehicle.advance_to(vehicle.sim_time_s + 0.1)
    assert vehicle.state().mode is FlightMode.RTL


def test_px4_manual_control_loss_runs_nav_rcl_act() -> None:
    with Vehicle(yaw_enu_rad=math.pi / 2) as vehicle:
        vehicle.configure_rc(Personality.PX4)
        vehicle.params.set("NAV_RCL_ACT", 3)  # land
        take_off(vehicle)
        assert vehicle.set_mode(FlightMode.POSCTL) == Accepted()
        t_end = vehicle.sim_time_s + 2.0
        while vehicle.sim_time_s < t_end:
            vehicle.manual_control(300.0, 0.0, 500.0, 0.0)
            vehicle.advance_to(vehicle.sim_time_s + STEP_S)
        flying = vehicle.state()
        assert flying.mode is FlightMode.POSCTL and flying.vel_enu_m_s[1] > 1.0
        vehicle.advance_to(vehicle.sim_time_s + 0.4)
        assert vehicle.state().mode is FlightMode.POSCTL  # within COM_RC_LOSS_T (0.5 s)
        vehicle.advance_to(vehicle.sim_time_s + 0.3)
        assert vehicle.state().mode is FlightMode.LAND


def test_arming_and_disarming_by_stick_gesture(vehicle: Vehicle) -> None:
    vehicle.advance_to(vehicle.params.get("ARM_SETTLE_S"))
    assert vehicle.set_mode(FlightMode.POSCTL) == Accepted()
    assert not _sticks(vehicle, [1500, 1500, 1000, 2000], 1.5).armed  # not held 2 s yet
    assert _sticks(vehicle, [1500, 1500, 1000, 2000], 1.0).armed
    assert _sticks(vehicle, [1500, 1500, 1000, 1000], 2.5).armed is False
    vehicle.params.set("ARMING_RUDDER", 0)
    assert not _sticks(vehicle, [1500, 1500, 1000, 2000], 3.0).armed
