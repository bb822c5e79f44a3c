"""Preflight calibrations against a real ArduCopter drone process, with pymavlink.

Gyro, barometer, board level and simple accelerometer answered as ArduCopter answers them; the
compass through PREFLIGHT_CALIBRATION is UNSUPPORTED and through DO_START_MAG_CAL runs to a
MAG_CAL_REPORT; the six-point accelerometer calibration prompts for each position (STATUSTEXT and
COMMAND_LONG ACCELCAL_VEHICLE_POS), refuses the wrong position, takes the right one (and, in a
second run, an old GCS's COMMAND_ACK) and ends successful; armed, every calibration is refused.
"""

from __future__ import annotations

import pytest
from pymavlink.dialects.v20 import ardupilotmega as mavlink2

from tests.integration.pymavlink_gcs import PymavlinkGcs
from trisar_fleet.mavlink.calibration import POSITIONS

pytestmark = [pytest.mark.integration, pytest.mark.timeout(120)]
SPEEDUP = 4.0
CAL = mavlink2.MAV_CMD_PREFLIGHT_CALIBRATION
POS = mavlink2.MAV_CMD_ACCELCAL_VEHICLE_POS
OK, FAILED = mavlink2.MAV_RESULT_ACCEPTED, mavlink2.MAV_RESULT_FAILED


def _text(gcs: PymavlinkGcs, text: str, since: int) -> None:
    gcs.wait_msg("STATUSTEXT", lambda m: m.text == text, 5.0, since=since)


def _asked(gcs: PymavlinkGcs, position: int, since: int) -> None:
    gcs.wait_msg(
        "COMMAND_LONG", lambda m: m.command == POS and m.param1 == position, 5.0, since=since
    )


def _six_point(gcs: PymavlinkGcs, legacy: bool) -> None:
    k = len(gcs.seen)
    assert gcs.command(CAL, 0, 0, 0, 0, 1).result == OK
    for step, where in enumerate(POSITIONS, start=1):
        _text(gcs, f"Place vehicle {where} and press any key.", k)
        _asked(gcs, step, k)
        k = len(gcs.seen)
        if legacy:
            gcs.mav.command_ack_send(0, 1)  # what a GCS before ArduPilot 4 sends on a key
        else:
            if step == 2:
                assert gcs.command(POS, 5).result == FAILED  # not the position asked for
            assert gcs.command(POS, step).result == OK
    _text(gcs, "Calibration successful", k)
    _asked(gcs, mavlink2.ACCELCAL_VEHICLE_POS_SUCCESS, k)


def test_arducopter_calibrations(fleet) -> None:
    drone = fleet(count=1, speedup=SPEEDUP).drones[0]
    gcs = PymavlinkGcs(drone.gcs_host, drone.gcs_port)
    try:
        gcs.connect()
        assert gcs.command(CAL, 1).result == OK  # gyro
        k = len(gcs.seen)
        assert gcs.command(CAL, 0, 0, 1).result == OK  # barometer
        _text(gcs, "Updating barometer calibration", k)
        _text(gcs, "Barometer calibration complete", k)
        k = len(gcs.seen)
        assert gcs.command(CAL, 0, 0, 0, 0, 2).result == OK  # board level
        trim = gcs.wait_msg("STATUSTEXT", lambda m: m.text.startswith("Trim OK: "), 5.0, since=k)
        roll = float(trim.text.split("roll=")[1].split()[0])
        assert abs(roll) < 10.0
        assert gcs.command(CAL, 0, 0, 0, 0, 4).result == OK  # simple accelerometer
        assert gcs.command(CAL, 0, 1).result == mavlink2.MAV_RESULT_UNSUPPORTED  # compass here
        assert gcs.command(CAL).result == mavlink2.MAV_RESULT_UNSUPPORTED  # nothing asked

        k = len(gcs.seen)
        assert gcs.command(mavlink2.MAV_CMD_DO_START_MAG_CAL, 0, 1, 1).result == OK
        gcs.wait_msg("MAG_CAL_PROGRESS", lambda m: m.completion_pct > 0, 5.0, since=k)
        report = gcs.wait_msg("MAG_CAL_REPORT", lambda m: True, 10.0, since=k)
        assert report.cal_status == mavlink2.MAG_CAL_SUCCESS and report.autosaved == 1
        assert report.fitness < 16.0

        _six_point(gcs, legacy=False)
        _six_point(gcs, legacy=True)
        assert gcs.command(POS, 1).result == FAILED  # none running

        gcs.wait(
            "ready to arm",
            lambda: bool(
                gcs.last["SYS_STATUS"].onboard_control_sensors_health
                & mavlink2.MAV_SYS_STATUS_PREARM_CHECK
            ),
            20.0,
        )
        assert gcs.command(400, 1).result == OK
        gcs.wait("armed", gcs.armed, 5.0)
        for params in ((1,), (0, 0, 1), (0, 0, 0, 0, 1), (0, 0, 0, 0, 2)):
            k = len(gcs.seen)
            assert gcs.command(CAL, *params).result == FAILED
            _text(gcs, "Disarm to allow calibration", k)
        k = len(gcs.seen)
        assert gcs.command(mavlink2.MAV_CMD_DO_START_MAG_CAL, 0, 1, 1).result == FAILED
        _text(gcs, "Disarm for compass calibration", k)
    finally:
        gcs.close()
