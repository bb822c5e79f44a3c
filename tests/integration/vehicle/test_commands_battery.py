"""Bad setpoints and wrong-state commands are refused and change nothing; battery vs formula."""

from __future__ import annotations

import math

import pytest

from tests.integration.vehicle.conftest import fly, take_off
from trisar_fleet.contract.energy import EnergyModel
from trisar_fleet.contract.personality import FlightMode
from trisar_fleet.vehicle.types import Accepted, Refused, VelocitySetpoint
from trisar_fleet.vehicle.vehicle import Vehicle

pytestmark = [pytest.mark.integration, pytest.mark.timeout(60)]

BAD_SETPOINTS = [
    VelocitySetpoint((math.nan, 0.0, 0.0)),
    VelocitySetpoint((0.0, math.inf, 0.0)),
    VelocitySetpoint((1e9, 0.0, 0.0)),
    VelocitySetpoint((0.0, 0.0, -1e9)),
    VelocitySetpoint((1.0, 0.0, 0.0), yaw_enu_rad=math.nan),
    VelocitySetpoint((1.0, 0.0, 0.0), yaw_rate_rad_s=-math.inf),
]


def test_bad_setpoints_are_refused_reported_and_ignored(vehicle: Vehicle) -> None:
    take_off(vehicle)
    cruise = VelocitySetpoint((3.0, 0.0, 0.0))
    fly(vehicle, 4.0, cruise)
    vehicle.events  # noqa: B018  (drain)
    for bad in BAD_SETPOINTS:
        outcome = vehicle.set_velocity(bad)
        assert isinstance(outcome, Refused) and outcome.reason.startswith("Setpoint:")
        state = fly(vehicle, 0.5)
        assert abs(state.vel_enu_m_s[0] - 3.0) < 0.2  # still doing what it safely did
        assert state.mode is FlightMode.GUIDED
    texts = [e.text for e in vehicle.events]
    assert any("not finite" in t for t in texts) and any("absurd" in t for t in texts)


def test_wrong_state_commands_are_refused_and_change_nothing(vehicle: Vehicle) -> None:
    before = vehicle.state()
    refusals = [
        vehicle.takeoff(10.0),  # disarmed
        vehicle.set_velocity(VelocitySetpoint((1.0, 0.0, 0.0))),  # not GUIDED
        vehicle.rtl(),  # not flying
        vehicle.arm(),  # settling after boot
    ]
    for outcome in refusals:
        assert isinstance(outcome, Refused) and outcome.reason
    assert "settling" in refusals[3].reason and refusals[3].temporary
    vehicle.advance_to(0.5)
    after = vehicle.state()
    assert (after.mode, after.armed, after.landed) == (before.mode, before.armed, before.landed)
    assert math.dist(after.pos_enu_m, before.pos_enu_m) < 0.01
    take_off(vehicle)
    assert isinstance(vehicle.takeoff(5.0), Refused)  # already flying
    assert isinstance(vehicle.disarm(), Refused)  # flying
    assert isinstance(vehicle.set_mode(FlightMode.MANUAL), Accepted)  # the sticks fly it
    assert isinstance(vehicle.set_mode(FlightMode.GUIDED), Accepted)  # back before a period
    assert isinstance(vehicle.takeoff(math.nan), Refused)
    state = fly(vehicle, 2.0)
    assert state.armed and state.mode is FlightMode.GUIDED and abs(state.pos_enu_m[2] - 10) < 0.3


def test_arming_refused_with_low_battery_or_tilt() -> None:
    with Vehicle() as v:
        v.reset((0.0, 0.0, 0.0), battery_pct=20.0)
        v.advance_to(3.0)
        outcome = v.arm()
        assert isinstance(outcome, Refused) and "battery low" in outcome.reason
        assert not v.state().armed and not v.state().ready_to_arm
        assert v.arm(force=True) == Accepted()


def test_battery_drain_matches_the_formula_from_fdm_velocity_and_accel(vehicle: Vehicle) -> None:
    take_off(vehicle, settle_s=1.0)
    model = EnergyModel()
    prev = vehicle.state()
    expected = prev.battery_pct
    for i in range(100):
        sp = VelocitySetpoint((8.0 * math.sin(i / 10.0), 6.0, 1.0 * math.cos(i / 7.0)))
        vehicle.set_velocity(sp)
        for _ in range(5):  # one control period each: the vehicle's own accel sampling
            vehicle.advance_to(vehicle.sim_time_s + vehicle.period_s)
            s = vehicle.state()
            dv = [
                (a - b) / vehicle.period_s
                for a, b in zip(s.vel_enu_m_s, prev.vel_enu_m_s, strict=True)
            ]
            assert dv == pytest.approx(s.accel_enu_m_s2, abs=1e-9)
            expected -= model.drain_pct(
                math.hypot(*s.vel_enu_m_s), math.hypot(*dv), vehicle.period_s
            )
            prev = s
    assert vehicle.state().battery_pct == pytest.approx(expected, abs=1e-9)
