"""Telemetry messages: heartbeat fields and mode names as pymavlink prints them, honest bits."""

from __future__ import annotations

import math

import pytest
from pymavlink import mavutil
from pymavlink.dialects.v20 import ardupilotmega as mavlink2

from trisar_fleet.contract.frames import GeodeticOrigin
from trisar_fleet.contract.personality import FlightMode, Personality, mode_table
from trisar_fleet.mavlink import schedule as ids
from trisar_fleet.mavlink.messages import Identity, MessageBuilder, quaternion_from_rpy
from trisar_fleet.vehicle.types import NavStatus, VehicleState

ORIGIN = GeodeticOrigin(47.0, 8.0, 400.0)


def _state(**kw: object) -> VehicleState:
    base = dict(
        sim_time_s=12.345,
        pos_enu_m=(10.0, 20.0, 5.0),
        vel_enu_m_s=(1.0, 2.0, 0.5),
        accel_enu_m_s2=(0, 0, 0),
        attitude_rpy_rad=(0.1, -0.2, 1.0),
        body_rates_rad_s=(0, 0, 0),
        battery_pct=80.0,
        mode=FlightMode.GUIDED,
        armed=True,
        landed=False,
        ready_to_arm=False,
        home_enu_m=(0.0, 0.0, 0.0),
    )
    base.update(kw)
    return VehicleState(**base)  # type: ignore[arg-type]


def _builder(personality: Personality) -> MessageBuilder:
    return MessageBuilder(Identity(3, personality, mode_table(personality), ORIGIN))


@pytest.mark.parametrize(
    ("personality", "mode", "name"),
    [
        (Personality.ARDUCOPTER, FlightMode.GUIDED, "GUIDED"),
        (Personality.ARDUCOPTER, FlightMode.LAND, "LAND"),
        (Personality.ARDUCOPTER, FlightMode.RTL, "RTL"),
        (Personality.ARDUCOPTER, FlightMode.HOLD, "BRAKE"),
        (Personality.PX4, FlightMode.GUIDED, "OFFBOARD"),
        (Personality.PX4, FlightMode.HOLD, "LOITER"),
        (Personality.PX4, FlightMode.TAKEOFF, "TAKEOFF"),
    ],
)
def test_heartbeat_mode_names_as_pymavlink_prints(personality, mode, name) -> None:
    hb = _builder(personality).build(ids.HEARTBEAT, _state(mode=mode))
    assert mavutil.mode_string_v10(hb) == name
    assert hb.type == mavlink2.MAV_TYPE_QUADROTOR and hb.autopilot == personality.mav_autopilot
    assert hb.base_mode & mavlink2.MAV_MODE_FLAG_CUSTOM_MODE_ENABLED
    assert hb.base_mode & mavlink2.MAV_MODE_FLAG_SAFETY_ARMED
    assert hb.system_status == mavlink2.MAV_STATE_ACTIVE


def test_disarmed_heartbeat_is_standby_and_unarmed() -> None:
    hb = _builder(Personality.ARDUCOPTER).build(
        ids.HEARTBEAT, _state(armed=False, landed=True, mode=FlightMode.MANUAL)
    )
    assert not hb.base_mode & mavlink2.MAV_MODE_FLAG_SAFETY_ARMED
    assert hb.system_status == mavlink2.MAV_STATE_STANDBY and hb.custom_mode == 0


def test_prearm_bit_only_when_ready() -> None:
    b = _builder(Personality.PX4)
    s = b.build(ids.SYS_STATUS, _state(armed=False, ready_to_arm=False))
    assert not s.onboard_control_sensors_health & mavlink2.MAV_SYS_STATUS_PREARM_CHECK
    assert not s.onboard_control_sensors_health & mavlink2.MAV_SYS_STATUS_SENSOR_GPS
    s = b.build(ids.SYS_STATUS, _state(armed=False, ready_to_arm=True))
    assert s.onboard_control_sensors_health & mavlink2.MAV_SYS_STATUS_PREARM_CHECK
    for bit in ("3D_GYRO", "3D_ACCEL", "3D_MAG", "GPS"):
        flag = getattr(mavlink2, f"MAV_SYS_STATUS_SENSOR_{bit}")
        assert s.onboard_control_sensors_present & flag and s.onboard_control_sensors_health & flag


def test_positions_go_through_frames() -> None:
    b = _builder(Personality.ARDUCOPTER)
    lp = b.build(ids.LOCAL_POSITION_NED, _state())
    assert (lp.x, lp.y, lp.z) == pytest.approx((20.0, 10.0, -5.0))
    assert (lp.vx, lp.vy, lp.vz) == pytest.approx((2.0, 1.0, -0.5))
    assert lp.time_boot_ms == 12345
    gp = b.build(ids.GLOBAL_POSITION_INT, _state())
    assert gp.relative_alt == 5000 and gp.alt == 405000
    assert gp.lat > 47.0 * 1e7 and gp.lon > 8.0 * 1e7
    assert gp.vx == 200 and gp.vy == 100 and gp.vz == -50


def test_quaternion_matches_euler() -> None:
    w, x, y, z = quaternion_from_rpy(0.0, 0.0, math.pi / 2)
    assert (w, x, y, z) == pytest.approx((math.cos(math.pi / 4), 0, 0, math.sin(math.pi / 4)))
    assert math.isclose(sum(q * q for q in quaternion_from_rpy(0.3, -0.2, 2.0)), 1.0)


def test_every_streamed_id_builds() -> None:
    b = _builder(Personality.PX4)
    for msg_id in [*ids.DEFAULT_RATES_HZ, ids.AUTOPILOT_VERSION]:
        assert b.build(msg_id, _state()).get_msgId() == msg_id


def test_sensor_health_latches_once_settled() -> None:
    b = _builder(Personality.ARDUCOPTER)
    gps = 32
    booting = b.build(ids.SYS_STATUS, _state(armed=False, ready_to_arm=False))
    assert not booting.onboard_control_sensors_health & gps
    b.build(ids.SYS_STATUS, _state(armed=False, ready_to_arm=True))
    later = b.build(ids.SYS_STATUS, _state(armed=False, ready_to_arm=False, battery_pct=5.0))
    assert later.onboard_control_sensors_health & gps  # a low battery is no GPS problem
    assert b.build(ids.GPS_RAW_INT, _state(armed=False, ready_to_arm=False)).fix_type == 3


def test_a_deferred_nav_status_is_asked_for_once_and_a_set_one_replaces_it() -> None:
    b = _builder(Personality.ARDUCOPTER)
    asked: list[NavStatus] = []
    nav = NavStatus((1.0, 2.0, 3.0), None, 2, 4, 3)

    def source() -> NavStatus:
        asked.append(nav)
        return nav

    b.nav_from(source)
    assert asked == []  # nothing shown yet: nothing built
    assert b.nav is nav and b.nav is nav and len(asked) == 1
    b.nav_from(source)
    b.fix_nav()
    assert len(asked) == 2
    b.nav_from(source)
    b.restart()
    assert b.nav.target_enu_m is None and len(asked) == 2
