"""RC over pymavlink against a real ArduCopter-personality drone (docs/manual-flight.md).

One drone process flies the whole story: RC_CHANNELS and SERVO_OUTPUT_RAW stream the neutral
transmitter; RC_CHANNELS_OVERRIDE overrides and releases channels; a LOITER flight by overrides
holds with the sticks centred and moves the way the pitch stick points; with the transmitter off
(SIM_RC_FAIL 1) the radio failsafe takes the copter home once the overrides stop and lapse after
RC_OVERRIDE_TIME. Times are sim time (time_boot_ms); the drone runs faster than real time.
"""

from __future__ import annotations

import math

import pytest
from pymavlink.dialects.v20 import ardupilotmega as mavlink2

from tests.integration.pymavlink_gcs import PymavlinkGcs

pytestmark = [pytest.mark.integration, pytest.mark.timeout(150)]
SPEEDUP = 4.0
IGNORE = 65535
CENTRED = [1500, 1500, 1500, 1500]


def _sim_s(gcs: PymavlinkGcs) -> float:
    return gcs.last["LOCAL_POSITION_NED"].time_boot_ms / 1000.0


def _ned(gcs: PymavlinkGcs) -> tuple[float, float, float]:
    m = gcs.last["LOCAL_POSITION_NED"]
    return m.x, m.y, m.z


def _override(gcs: PymavlinkGcs, sticks: list[int]) -> None:
    values = [*sticks, *([IGNORE] * (8 - len(sticks)))]
    gcs.mav.rc_channels_override_send(1, 1, *values)


def _fly(gcs: PymavlinkGcs, sticks: list[int], sim_s: float) -> None:
    """Hold the sticks for sim_s of sim time, re-sending the override as a joystick does."""
    t_end = _sim_s(gcs) + sim_s
    while _sim_s(gcs) < t_end:
        _override(gcs, sticks)
        gcs.pump(0.1)


def _set_param(gcs: PymavlinkGcs, name: str, value: float) -> float:
    k = len(gcs.seen)
    gcs.mav.param_set_send(1, 1, name.encode(), value, mavlink2.MAV_PARAM_TYPE_REAL32)
    reply = gcs.wait_msg("PARAM_VALUE", lambda m: m.param_id == name, 5.0, since=k)
    return float(reply.param_value)


def _channels(gcs: PymavlinkGcs, since: int) -> list[int]:
    msg = gcs.wait_msg("RC_CHANNELS", lambda m: True, 5.0, since=since)
    return [getattr(msg, f"chan{i}_raw") for i in range(1, 5)]


def test_rc_channels_overrides_loiter_flight_and_radio_failsafe(fleet) -> None:
    drone = fleet(count=1, speedup=SPEEDUP).drones[0]
    gcs = PymavlinkGcs(drone.gcs_host, drone.gcs_port)
    try:
        gcs.connect()
        first = gcs.wait_msg("RC_CHANNELS", lambda m: True, 10.0, since=0)
        assert first.chancount == 16
        assert _channels(gcs, 0) == [1500, 1500, 1000, 1500]  # throttle low, sticks centred
        servo = gcs.wait_msg("SERVO_OUTPUT_RAW", lambda m: True, 10.0, since=0)
        assert (servo.servo1_raw, servo.servo4_raw, servo.servo5_raw) == (1000, 1000, 0)

        # Override, then release channel 3 (0) and leave channel 2 (UINT16_MAX).
        _override(gcs, [1500, 1400, 1600, 1500])
        gcs.wait("override shown", lambda: gcs.last["RC_CHANNELS"].chan3_raw == 1600, 5.0)
        gcs.mav.rc_channels_override_send(1, 1, IGNORE, IGNORE, 0, *([IGNORE] * 5))
        gcs.wait("ch3 released", lambda: gcs.last["RC_CHANNELS"].chan3_raw == 1000, 5.0)
        assert gcs.last["RC_CHANNELS"].chan2_raw == 1400
        assert _set_param(gcs, "RC_OVERRIDE_TIME", 3.0) == 3.0

        gcs.wait(
            "pre-arm ok",
            lambda: bool(
                "SYS_STATUS" in gcs.last
                and gcs.last["SYS_STATUS"].onboard_control_sensors_health
                & mavlink2.MAV_SYS_STATUS_PREARM_CHECK
            ),
            20.0,
        )
        gcs.conn.set_mode("GUIDED")
        gcs.wait("GUIDED", lambda: gcs.mode() == "GUIDED", 5.0)
        assert gcs.command(400, 1).result == mavlink2.MAV_RESULT_ACCEPTED
        assert gcs.command(22, 0, 0, 0, 0, 0, 0, 10.0).result == mavlink2.MAV_RESULT_ACCEPTED
        gcs.wait("10 m", lambda: "GLOBAL_POSITION_INT" in gcs.last and gcs.rel_alt_m() > 9.5, 40.0)
        busy = gcs.wait_msg("SERVO_OUTPUT_RAW", lambda m: m.servo1_raw > 1300, 10.0)
        assert 1300 < busy.servo3_raw < 2000  # hovering motors

        # LOITER with the sticks centred (throttle mid) holds.
        _fly(gcs, CENTRED, 0.5)
        gcs.conn.set_mode("LOITER")
        gcs.wait("LOITER", lambda: gcs.mode() == "LOITER", 5.0)
        _fly(gcs, CENTRED, 2.0)
        x0, y0, z0 = _ned(gcs)
        _fly(gcs, CENTRED, 4.0)
        x1, y1, z1 = _ned(gcs)
        assert math.hypot(x1 - x0, y1 - y0) < 0.5 and abs(z1 - z0) < 0.5

        # Pitch pushed (low PWM on channel 2) flies along the heading.
        yaw = gcs.last["ATTITUDE"].yaw
        _fly(gcs, [1500, 1300, 1500, 1500], 4.0)
        x2, y2, _ = _ned(gcs)
        along = (x2 - x1) * math.cos(yaw) + (y2 - y1) * math.sin(yaw)
        across = -(x2 - x1) * math.sin(yaw) + (y2 - y1) * math.cos(yaw)
        assert along > 5.0 and abs(across) < 1.0

        # Centred again: it brakes and holds the new point.
        _fly(gcs, CENTRED, 4.0)
        x3, y3, _ = _ned(gcs)
        _fly(gcs, CENTRED, 3.0)
        x4, y4, _ = _ned(gcs)
        assert math.hypot(x4 - x3, y4 - y3) < 0.5 and math.hypot(x3 - x2, y3 - y2) < 8.0

        # No transmitter: the overrides are all the RC there is; when they stop, RTL.
        assert _set_param(gcs, "SIM_RC_FAIL", 1) == 1
        _fly(gcs, CENTRED, 1.0)
        assert gcs.mode() == "LOITER"
        k = len(gcs.seen)
        t_last = _sim_s(gcs)
        gcs.wait("radio failsafe RTL", lambda: gcs.mode() == "RTL", 20.0)
        lapsed_s = _sim_s(gcs) - t_last
        assert 2.4 <= lapsed_s <= 4.0  # RC_OVERRIDE_TIME (3 s) after the last override, +- 5 Hz
        gcs.wait_msg("STATUSTEXT", lambda m: "Radio failsafe" in m.text, 5.0, since=k)
        dead = gcs.wait_msg("RC_CHANNELS", lambda m: True, 5.0)
        assert dead.chancount == 0 and dead.rssi == 255
    finally:
        gcs.close()
