"""Calibrations against a fake vehicle: PX4's [cal] sequence, the compass job, resets."""

from __future__ import annotations

from pymavlink.dialects.v20 import ardupilotmega as mavlink2

from trisar_fleet.contract.personality import FlightMode, Personality
from trisar_fleet.mavlink.calibration import MAG_CAL_S, PX4_CAL_S, Calibrations
from trisar_fleet.mavlink.commands import ACCEPTED, DENIED, FAILED, UNSUPPORTED
from trisar_fleet.vehicle.types import VehicleState

STATE = VehicleState(
    0.0,
    (0.0, 0.0, 0.0),
    (0.0, 0.0, 0.0),
    (0.0, 0.0, 0.0),
    (0.02, -0.01, 0.0),
    (0.0, 0.0, 0.0),
    100.0,
    FlightMode.MANUAL,
    False,
    True,
    True,
    (0.0, 0.0, 0.0),
)


class Rig:
    """A Calibrations with its sends, texts and reboots recorded."""

    def __init__(self, personality: Personality) -> None:
        self.state = STATE
        self.sent: list[object] = []
        self.texts: list[tuple[int, str]] = []
        self.reboots = 0
        self.cal = Calibrations(
            personality,
            mavlink2.MAVLink(None),
            send=self.sent.append,
            statustext=lambda sev, text: self.texts.append((sev, text)),
            state=lambda: self.state,
            reboot=self._reboot,
        )

    def _reboot(self) -> None:
        self.reboots += 1

    def run(self, command: int, *params: float, now_s: float = 0.0) -> int:
        p = (*params, *([0.0] * (7 - len(params))))
        return self.cal.handlers[command](p, now_s).result


def test_px4_runs_one_calibration_at_a_time_with_its_cal_messages() -> None:
    rig = Rig(Personality.PX4)
    cal = mavlink2.MAV_CMD_PREFLIGHT_CALIBRATION
    assert rig.run(cal, 1) == ACCEPTED
    assert rig.texts[-1][1] == "[cal] calibration started: 2 gyro"
    assert rig.run(cal, 0, 0, 1) == DENIED  # one at a time
    rig.cal.service(PX4_CAL_S - 0.01)
    assert rig.texts[-1][1] == "[cal] calibration started: 2 gyro"
    rig.cal.service(PX4_CAL_S)
    assert [t for _, t in rig.texts[-2:]] == [
        "[cal] progress <100>",
        "[cal] calibration done: gyro",
    ]
    assert rig.run(cal, 0, 0, 0, 0, 2) == ACCEPTED and "level" in rig.texts[-1][1]
    assert rig.run(cal) == UNSUPPORTED
    assert mavlink2.MAV_CMD_DO_START_MAG_CAL not in rig.cal.handlers
    rig.state = STATE._replace(armed=True)
    assert rig.run(cal, 1) == DENIED


def test_arducopter_level_reports_the_airframes_tilt_and_refuses_past_10_degrees() -> None:
    rig = Rig(Personality.ARDUCOPTER)
    cal = mavlink2.MAV_CMD_PREFLIGHT_CALIBRATION
    assert rig.run(cal, 0, 0, 0, 0, 2) == ACCEPTED
    assert rig.texts[-1][1] == "Trim OK: roll=1.15 pitch=-0.57 yaw=0.00"
    rig.state = STATE._replace(attitude_rpy_rad=(0.2, 0.0, 0.0))
    assert rig.run(cal, 0, 0, 0, 0, 2) == FAILED
    assert rig.texts[-1][1] == "trim over maximum of 10 degrees"


def test_compass_without_autosave_waits_for_accept_and_can_reboot() -> None:
    rig = Rig(Personality.ARDUCOPTER)
    start = mavlink2.MAV_CMD_DO_START_MAG_CAL
    accept = mavlink2.MAV_CMD_DO_ACCEPT_MAG_CAL
    assert rig.run(accept) == FAILED  # nothing to accept
    assert rig.run(start, 0, 0, 0, 1.0, 1) == ACCEPTED  # no autosave, 1 s delay, reboot after
    rig.cal.service(0.5)
    progress = [m for m in rig.sent if m.get_type() == "MAG_CAL_PROGRESS"]
    assert progress[-1].cal_status == mavlink2.MAG_CAL_WAITING_TO_START
    t = 0.5
    while not any(m.get_type() == "MAG_CAL_REPORT" for m in rig.sent):
        t += 0.25
        rig.cal.service(t)
        assert t < 1.0 + MAG_CAL_S + 1.0
    assert t >= 1.0 + MAG_CAL_S
    report = next(m for m in rig.sent if m.get_type() == "MAG_CAL_REPORT")
    assert report.autosaved == 0 and report.cal_status == mavlink2.MAG_CAL_SUCCESS
    assert rig.cal.saved_mag_offsets is None and rig.reboots == 0
    assert rig.run(accept) == ACCEPTED
    assert rig.cal.saved_mag_offsets is not None and rig.reboots == 1
    assert rig.run(accept) == ACCEPTED and rig.reboots == 1  # MAVProxy accepts after autosave


def test_an_autosaved_compass_may_still_be_accepted_and_a_cancel_forgets_it() -> None:
    rig = Rig(Personality.ARDUCOPTER)
    assert rig.run(mavlink2.MAV_CMD_DO_START_MAG_CAL, 0, 1, 1) == ACCEPTED
    rig.cal.service(MAG_CAL_S + 0.1)
    assert rig.cal.saved_mag_offsets is not None and rig.reboots == 0
    assert rig.run(mavlink2.MAV_CMD_DO_ACCEPT_MAG_CAL, 1) == ACCEPTED
    assert rig.run(mavlink2.MAV_CMD_DO_CANCEL_MAG_CAL) == ACCEPTED
    assert rig.run(mavlink2.MAV_CMD_DO_ACCEPT_MAG_CAL, 1) == FAILED


def test_a_reset_abandons_the_six_point_calibration() -> None:
    rig = Rig(Personality.ARDUCOPTER)
    assert rig.run(mavlink2.MAV_CMD_PREFLIGHT_CALIBRATION, 0, 0, 0, 0, 1) == ACCEPTED
    assert rig.cal.accel_step == 1
    rig.cal.reset()
    assert rig.run(mavlink2.MAV_CMD_ACCELCAL_VEHICLE_POS, 1) == FAILED
