"""The bridge's telemetry folding: frames, units and finite-difference acceleration."""

from __future__ import annotations

import pytest
from pymavlink.dialects.v20 import common as mav

from trisar_fleet.contract.frames import GeodeticOrigin, enu_to_geodetic
from trisar_fleet.contract.personality import FlightMode
from trisar_gcs.links.bridge import TelemetryAssembler

ORIGIN = GeodeticOrigin(47.397742, 8.545594, 488.0)


def _global(
    t_ms: int, pos_enu: tuple[float, float, float], vel_ned_cm: tuple[int, int, int]
) -> mav.MAVLink_message:
    lat, lon, alt = enu_to_geodetic(pos_enu, ORIGIN)
    return mav.MAVLink_global_position_int_message(
        t_ms, round(lat * 1e7), round(lon * 1e7), round(alt * 1000), 0, *vel_ned_cm, 0
    )


def test_global_position_becomes_local_enu_with_acceleration() -> None:
    asm = TelemetryAssembler(3, ORIGIN)
    asm.take(mav.MAVLink_battery_status_message(0, 0, 0, 0, [0] * 10, 0, 0, 0, 87))
    asm.take(mav.MAVLink_extended_sys_state_message(0, 2))  # in air
    asm.take(mav.MAVLink_heartbeat_message(2, 3, 128 | 1, 4, 4, 3))
    asm.set_mode(FlightMode.GUIDED)
    first = asm.take(_global(1000, (10.0, 20.0, 5.0), (100, 0, 0)))
    second = asm.take(_global(1500, (10.0, 20.5, 5.0), (200, 0, -100)))
    assert first is not None and second is not None
    assert second.vehicle_id == 3 and second.sim_time_s == 1.5
    assert second.pos_enu_m == pytest.approx((10.0, 20.5, 5.0), abs=0.02)
    assert second.vel_enu_m_s == pytest.approx((0.0, 2.0, 1.0))  # north 2, up 1
    assert second.accel_enu_m_s2 == pytest.approx((0.0, 2.0, 2.0))  # over 0.5 s
    assert second.battery_pct == 87.0 and second.armed and not second.landed
    assert second.mode == "guided"


def test_without_origin_local_ned_is_used_and_global_ignored() -> None:
    asm = TelemetryAssembler(1, None)
    assert asm.take(_global(1000, (1.0, 2.0, 3.0), (0, 0, 0))) is None
    state = asm.take(mav.MAVLink_local_position_ned_message(200, 2.0, 1.0, -3.0, 0.0, 0.0, 0.0))
    assert state is not None and state.pos_enu_m == (1.0, 2.0, 3.0)
    assert state.battery_pct == 100.0 and state.landed  # nothing said otherwise yet
