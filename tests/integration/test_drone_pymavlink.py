"""pymavlink drives an ArduCopter-personality drone as ArduPilot's Copter docs do.

GUIDED -> arm -> NAV_TAKEOFF -> SET_POSITION_TARGET_LOCAL_NED velocity (type_mask 3527) -> the
copter stops about GUID_TIMEOUT (3 s) after setpoints stop -> RTL mode -> LAND mode. Times are
measured in sim time (time_boot_ms), so the drone runs faster than real time.
"""

from __future__ import annotations

import math

import pytest
from pymavlink.dialects.v20 import ardupilotmega as mavlink2

from tests.integration.pymavlink_gcs import PymavlinkGcs

pytestmark = [pytest.mark.integration, pytest.mark.timeout(120)]
SPEEDUP = 4.0
VELOCITY_ONLY = 3527


def _speed(gcs: PymavlinkGcs) -> float:
    m = gcs.last["LOCAL_POSITION_NED"]
    return math.hypot(m.vx, m.vy)


def _sim_s(gcs: PymavlinkGcs) -> float:
    return gcs.last["LOCAL_POSITION_NED"].time_boot_ms / 1000.0


def test_pymavlink_guided_takeoff_velocity_timeout_rtl_land(fleet) -> None:
    drone = fleet(count=1, speedup=SPEEDUP).drones[0]
    gcs = PymavlinkGcs(drone.gcs_host, drone.gcs_port)
    try:
        hb = gcs.connect()
        assert hb.autopilot == mavlink2.MAV_AUTOPILOT_ARDUPILOTMEGA and hb.type == 2
        assert gcs.mode() == "STABILIZE"
        gcs.wait(
            "pre-arm ok",
            lambda: (
                "SYS_STATUS" in gcs.last
                and bool(
                    gcs.last["SYS_STATUS"].onboard_control_sensors_health
                    & mavlink2.MAV_SYS_STATUS_PREARM_CHECK
                )
            ),
            20.0,
        )
        gcs.conn.set_mode("GUIDED")
        gcs.wait("GUIDED", lambda: gcs.mode() == "GUIDED", 5.0)
        assert gcs.command(400, 1).result == mavlink2.MAV_RESULT_ACCEPTED
        gcs.wait("armed", gcs.armed, 5.0)
        ack = gcs.command(22, 0, 0, 0, 0, 0, 0, 10.0)
        assert ack.result == mavlink2.MAV_RESULT_ACCEPTED
        gcs.wait("10 m", lambda: "GLOBAL_POSITION_INT" in gcs.last and gcs.rel_alt_m() > 9.5, 40.0)
        assert gcs.mode() == "GUIDED"  # ArduCopter stays GUIDED through a guided take-off

        # Velocity setpoints at ~10 Hz wall for 3 s of sim time, then silence.
        t_start = _sim_s(gcs)
        while _sim_s(gcs) < t_start + 3.0:
            gcs.mav.set_position_target_local_ned_send(
                0,
                1,
                1,
                mavlink2.MAV_FRAME_LOCAL_NED,
                VELOCITY_ONLY,
                0,
                0,
                0,
                3.0,
                0.0,
                0.0,
                0,
                0,
                0,
                0,
                0,
            )
            gcs.pump(0.1)
        t_last = _sim_s(gcs)
        assert _speed(gcs) > 2.5, "the copter flies the setpoint"
        gcs.wait(
            "still flying 2 s after the last setpoint", lambda: _sim_s(gcs) >= t_last + 2.0, 10.0
        )
        assert _speed(gcs) > 2.0, "GUID_TIMEOUT must not stop it before ~3 s"
        gcs.wait("stopped", lambda: _speed(gcs) < 0.3, 15.0)
        stopped_after = _sim_s(gcs) - t_last
        assert 2.5 <= stopped_after <= 6.0, f"stopped {stopped_after:.1f} s after the last setpoint"

        gcs.conn.set_mode("RTL")
        gcs.wait("RTL", lambda: gcs.mode() == "RTL", 5.0)
        assert gcs.last["HEARTBEAT"].custom_mode == 6
        gcs.wait("heading home", lambda: gcs.last["LOCAL_POSITION_NED"].x < 5.0, 40.0)
        gcs.conn.set_mode("LAND")
        gcs.wait("LAND", lambda: gcs.mode() == "LAND", 5.0)
        assert gcs.last["HEARTBEAT"].custom_mode == 9
        gcs.wait("landed and disarmed", lambda: not gcs.armed(), 60.0)
        assert gcs.rel_alt_m() < 0.5
        assert gcs.last["EXTENDED_SYS_STATE"].landed_state == mavlink2.MAV_LANDED_STATE_ON_GROUND
    finally:
        gcs.close()
