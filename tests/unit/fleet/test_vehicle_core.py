"""Pure parts of the vehicle: parameter table, controller maths, failsafe logic, mode rules."""

from __future__ import annotations

import math

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from trisar_fleet.contract.energy import EnergyModel
from trisar_fleet.contract.personality import FlightMode
from trisar_fleet.vehicle import commands
from trisar_fleet.vehicle.autopilot import Autopilot
from trisar_fleet.vehicle.battery import Battery
from trisar_fleet.vehicle.control import GRAVITY_M_S2, accel_to_attitude, sqrt_speed
from trisar_fleet.vehicle.errors import ParamError
from trisar_fleet.vehicle.failsafe import FailsafeMonitor
from trisar_fleet.vehicle.params import PARAM_SPECS, FailsafeAction, ParamTable
from trisar_fleet.vehicle.types import (
    Accepted,
    FdmSample,
    Geofence,
    Refused,
    VelocitySetpoint,
)


def _sample(t: float, z: float = 0.0, agl: float = 0.0) -> FdmSample:
    return FdmSample(t, (0.0, 0.0, z), (0.0, 0.0, 0.0), (0.0, 0.0, 0.0), (0.0, 0.0, 0.0), agl)


# ----- parameter table -------------------------------------------------------------------------
def test_every_param_has_a_short_name_unit_doc_and_default_in_range() -> None:
    table = ParamTable()
    assert len(table) == len(PARAM_SPECS) >= 30
    for spec in table.list():
        assert len(spec.name) <= 16 and spec.unit and spec.doc
        assert spec.min_value <= table.get(spec.name) <= spec.max_value
    for name in (
        "GUID_TIMEOUT",
        "FS_GCS_ENABLE",
        "FS_GCS_TIMEOUT",
        "BATT_LOW_PCT",
        "BATT_CRT_PCT",
        "FENCE_ACTION",
        "TKOFF_ALT",
        "SPD_MAX_XY",
    ):
        assert name in table


def test_param_set_checks_name_range_type_and_counts_versions() -> None:
    table = ParamTable()
    v0 = table.version
    assert table.set("GUID_TIMEOUT", 5) == 5.0
    assert table.set("FS_GCS_ENABLE", 2.0) == 2 and isinstance(table.get("FS_GCS_ENABLE"), int)
    assert table.version == v0 + 2
    for name, value, words in [
        ("NOPE", 1.0, "no such"),
        ("GUID_TIMEOUT", -1.0, "outside"),
        ("GUID_TIMEOUT", math.nan, "not finite"),
        ("FS_GCS_ENABLE", 1.5, "not an integer"),
    ]:
        with pytest.raises(ParamError, match=words):
            table.set(name, value)
    assert table.get("GUID_TIMEOUT") == 5.0 and table.version == v0 + 2
    assert table.action("FS_GCS_ENABLE") is FailsafeAction.LAND


# ----- controller maths ------------------------------------------------------------------------
def test_accel_to_attitude_hover_and_forward_tilt() -> None:
    roll, pitch, thrust = accel_to_attitude((0.0, 0.0, 0.0), 0.0, 1.5, 0.6, 32.0)
    assert (roll, pitch) == (0.0, 0.0) and thrust == pytest.approx(1.5 * GRAVITY_M_S2)
    # Heading north (NED yaw 0), accelerate north by g: pitch nose down 45 deg.
    roll, pitch, thrust = accel_to_attitude((0.0, GRAVITY_M_S2, 0.0), 0.0, 1.5, 1.2, 100.0)
    assert pitch == pytest.approx(-math.pi / 4) and roll == pytest.approx(0.0, abs=1e-12)
    assert thrust == pytest.approx(1.5 * GRAVITY_M_S2 * math.sqrt(2))
    # Heading east (NED yaw pi/2), accelerate east: also nose down; north then is a left roll.
    _, pitch_e, _ = accel_to_attitude((3.0, 0.0, 0.0), math.pi / 2, 1.5, 1.2, 100.0)
    roll_n, _, _ = accel_to_attitude((0.0, 3.0, 0.0), math.pi / 2, 1.5, 1.2, 100.0)
    assert pitch_e < 0.0 and roll_n < 0.0


def test_accel_to_attitude_limits_tilt_and_thrust() -> None:
    roll, pitch, thrust = accel_to_attitude((50.0, 0.0, 0.0), 0.0, 1.5, math.radians(35), 15.0)
    tilt = math.acos(math.cos(roll) * math.cos(pitch))
    assert tilt == pytest.approx(math.radians(35), abs=1e-9)
    assert thrust == 15.0  # 1.5 kg * g / cos(35 deg) = 18 N would exceed the limit


def test_sqrt_speed_is_linear_near_capped_far_and_continuous() -> None:
    assert sqrt_speed(0.5, 10.0, 2.0, 1.0) == pytest.approx(0.5)
    assert sqrt_speed(1000.0, 10.0, 2.0, 1.0) == 10.0
    d_lin = 2.0
    assert sqrt_speed(d_lin - 1e-9, 10, 2.0, 1.0) == pytest.approx(
        sqrt_speed(d_lin + 1e-9, 10, 2.0, 1.0)
    )


# ----- failsafe logic --------------------------------------------------------------------------
def _check(
    mon: FailsafeMonitor,
    t: float,
    table: ParamTable,
    *,
    battery: float = 90.0,
    pos: tuple[float, float, float] = (0.0, 0.0, 10.0),
    fence: Geofence | None = None,
) -> list[str]:
    return [
        f.name
        for f in mon.check(
            t, pos_enu_m=pos, battery_pct=battery, airborne=True, fence=fence, params=table
        )
    ]


def test_gcs_loss_needs_a_heard_gcs_fires_once_and_rearms_on_regain() -> None:
    table, mon = ParamTable(), FailsafeMonitor()
    table.set("FS_GCS_ENABLE", FailsafeAction.RTL)
    assert _check(mon, 100.0, table) == []  # never heard: never fires
    mon.gcs_heartbeat(100.0)
    assert _check(mon, 105.0, table) == []
    assert _check(mon, 105.1, table) == ["gcs"]
    assert _check(mon, 106.0, table) == []  # latched
    assert mon.gcs_heartbeat(107.0) == "Failsafe: GCS link regained"
    assert _check(mon, 112.2, table) == ["gcs"]
    table.set("FS_GCS_ENABLE", 0)
    mon.gcs_heartbeat(200.0)
    assert _check(mon, 300.0, table) == []


def test_battery_low_then_critical_each_once() -> None:
    table, mon = ParamTable(), FailsafeMonitor()
    assert _check(mon, 0.0, table, battery=20.5) == []
    assert _check(mon, 1.0, table, battery=19.9) == ["batt_low"]
    assert _check(mon, 2.0, table, battery=15.0) == []
    assert _check(mon, 3.0, table, battery=9.9) == ["batt_crt"]
    assert _check(mon, 4.0, table, battery=5.0) == []


def test_geofence_sides_and_ceiling_and_disable() -> None:
    table, mon = ParamTable(), FailsafeMonitor()
    fence = Geofence((-10.0, -10.0, -1.0), (10.0, 10.0, 20.0))
    assert _check(mon, 0.0, table, pos=(9.0, -9.0, 19.0), fence=fence) == []
    assert _check(mon, 1.0, table, pos=(0.0, 0.0, 20.5), fence=fence) == ["fence"]
    assert _check(mon, 2.0, table, pos=(0.0, 0.0, 5.0), fence=fence) == []
    assert _check(mon, 3.0, table, pos=(-10.5, 0.0, 5.0), fence=fence) == ["fence"]
    table.set("FENCE_ENABLE", 0)
    assert _check(mon, 4.0, table, pos=(0.0, 0.0, 5.0), fence=fence) == []
    assert _check(mon, 5.0, table, pos=(50.0, 0.0, 5.0), fence=fence) == []
    with pytest.raises(ValueError, match="geofence x"):
        Geofence((1.0, 0.0, 0.0), (1.0, 1.0, 1.0))


# ----- mode rules ------------------------------------------------------------------------------
def _autopilot(t: float = 5.0) -> Autopilot:
    ap = Autopilot(ParamTable(), 1.5, 32.0)
    ap.boot(_sample(0.0))
    ap.nav = _sample(t)
    return ap


def test_arming_checks_give_reasons() -> None:
    ap = _autopilot(t=1.0)
    out = commands.arm(ap, 100.0, force=False)
    assert isinstance(out, Refused) and "settling" in out.reason and out.temporary
    ap.nav = _sample(5.0)
    out = commands.arm(ap, 10.0, force=False)
    assert isinstance(out, Refused) and "battery low" in out.reason and not out.temporary
    ap.nav = FdmSample(5.0, (0, 0, 0), (0, 0, 0), (0.5, 0.0, 0.0), (0, 0, 0), 0.0)
    out = commands.arm(ap, 100.0, force=False)
    assert isinstance(out, Refused) and "not level" in out.reason
    ap.nav = _sample(5.0)
    assert commands.set_mode(ap, FlightMode.LAND) == Accepted()
    out = commands.arm(ap, 100.0, force=False)
    assert isinstance(out, Refused) and "not armable" in out.reason
    assert not ap.armed
    assert commands.set_mode(ap, FlightMode.GUIDED) == Accepted()
    assert commands.arm(ap, 100.0, force=False) == Accepted() and ap.armed
    assert commands.arm(ap, 100.0, force=False) == Accepted()  # idempotent


def test_takeoff_reports_takeoff_and_refusals_change_nothing() -> None:
    ap = _autopilot()
    assert isinstance(commands.takeoff(ap, 10.0), Refused)  # disarmed
    assert ap.mode is FlightMode.MANUAL
    assert isinstance(commands.fly_velocity(ap, VelocitySetpoint((1.0, 0.0, 0.0))), Refused)
    commands.set_mode(ap, FlightMode.GUIDED)
    commands.arm(ap, 100.0, force=False)
    for bad in (math.nan, -1.0, 1e6):
        assert isinstance(commands.takeoff(ap, bad), Refused)
    assert ap.mode is FlightMode.GUIDED
    assert commands.takeoff(ap, 10.0) == Accepted() and ap.mode is FlightMode.TAKEOFF
    assert isinstance(commands.fly_velocity(ap, VelocitySetpoint((1.0, 0.0, 0.0))), Refused)


@pytest.mark.parametrize("vel", [(math.nan, 0.0, 0.0), (0.0, 0.0, math.inf), (1e9, 0.0, 0.0)])
def test_bad_setpoints_are_refused_in_guided(vel: tuple[float, float, float]) -> None:
    ap = _autopilot()
    commands.set_mode(ap, FlightMode.GUIDED)
    out = commands.setpoint_failure(VelocitySetpoint(vel), ap.params.values["SP_ABSURD"])
    assert isinstance(out, Refused) and out.reason.startswith("Setpoint:")
    assert ap.last_sp_s == 0.0  # nothing taken


@settings(max_examples=100, deadline=None)
@given(
    ae=st.floats(-4.0, 4.0),
    an=st.floats(-4.0, 4.0),
    au=st.floats(-3.0, 3.0),
    yaw=st.floats(-math.pi, math.pi),
)
def test_accel_to_attitude_thrust_vector_gives_the_acceleration(
    ae: float, an: float, au: float, yaw: float
) -> None:
    roll, pitch, thrust = accel_to_attitude((ae, an, au), yaw, 1.5, math.radians(60), 1e3)
    cr, sr, cp, sp, cy, sy = (
        math.cos(roll),
        math.sin(roll),
        math.cos(pitch),
        math.sin(pitch),
        math.cos(yaw),
        math.sin(yaw),
    )
    # Thrust acts along body -z; body z in NED is the third column of the ZYX rotation.
    f_ned = (
        -thrust * (cr * sp * cy + sr * sy),
        -thrust * (cr * sp * sy - sr * cy),
        -thrust * cr * cp,
    )
    f_enu = (f_ned[1], f_ned[0], -f_ned[2])
    assert f_enu == pytest.approx((1.5 * ae, 1.5 * an, 1.5 * (au + GRAVITY_M_S2)), abs=1e-9)


# ----- battery ---------------------------------------------------------------------------------
def test_battery_drains_by_the_contract_formula_and_stops_at_zero() -> None:
    model = EnergyModel()
    bat = Battery(model, 50.0)
    assert bat.drain(12.0, 3.0, 0.1) == pytest.approx(50.0 - model.drain_pct(12.0, 3.0, 0.1))
    bat.reset(0.01)
    assert bat.drain(15.0, 5.0, 1.0) == 0.0
    for bad in (-1.0, 101.0, math.nan):
        with pytest.raises(ValueError, match="battery_pct"):
            bat.reset(bad)
