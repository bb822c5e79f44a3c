"""Preflight calibrations answered as each stack answers them, with their prompts and outcome.

ArduCopter (docs/vehicle-mavlink.md#calibration): MAV_CMD_PREFLIGHT_CALIBRATION takes param 1 = 1
gyro, param 3 = 1 barometer, param 5 = 1 the six-point accelerometer calibration, 2 board level
(AHRS trim), 4 the simple accelerometer calibration, 76 force-save; the compass is not calibrated
there (param 2 = 1 is UNSUPPORTED) but by MAV_CMD_DO_START_MAG_CAL, with MAG_CAL_PROGRESS and a
MAG_CAL_REPORT. Armed, every one is refused: FAILED with "Disarm to allow calibration" (compass:
"Disarm for compass calibration"). The six-point calibration prompts with STATUSTEXT "Place
vehicle level and press any key." and a COMMAND_LONG MAV_CMD_ACCELCAL_VEHICLE_POS naming the
position (re-sent every second), and takes the ground station's ACCELCAL_VEHICLE_POS for that
position (ArduPilot >= 4) or any COMMAND_ACK (older GCSs); after the sixth it says "Calibration
successful" and sends ACCELCAL_VEHICLE_POS_SUCCESS. PX4 runs each calibration to its end with
its "[cal]" messages. The simulated sensors are ideal, so every calibration succeeds.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass

from pymavlink.dialects.v20 import ardupilotmega as mavlink2

from trisar_fleet.contract.personality import Personality
from trisar_fleet.mavlink.commands import ACCEPTED, DENIED, FAILED, UNSUPPORTED, Reply
from trisar_fleet.vehicle.types import VehicleState

CMD_PREFLIGHT_CALIBRATION = mavlink2.MAV_CMD_PREFLIGHT_CALIBRATION
CMD_DO_START_MAG_CAL = mavlink2.MAV_CMD_DO_START_MAG_CAL
CMD_DO_ACCEPT_MAG_CAL = mavlink2.MAV_CMD_DO_ACCEPT_MAG_CAL
CMD_DO_CANCEL_MAG_CAL = mavlink2.MAV_CMD_DO_CANCEL_MAG_CAL
CMD_ACCELCAL_VEHICLE_POS = mavlink2.MAV_CMD_ACCELCAL_VEHICLE_POS
POS_SUCCESS = mavlink2.ACCELCAL_VEHICLE_POS_SUCCESS
POSITIONS = (
    "level",
    "on its LEFT side",
    "on its RIGHT side",
    "nose DOWN",
    "nose UP",
    "on its BACK",
)
POSITION_REQUEST_S = 1.0  # ArduPilot re-sends the position it waits for
SAMPLE_S = 0.5  # one position's samples
MAG_CAL_S = 4.0  # the simulated compass dance, sim seconds
MAG_PROGRESS_S = 0.25
PX4_CAL_S = 1.0
TRIM_LIMIT_DEG = 10.0
FORCE_SAVE = 76
MAG_FITNESS = 4.2  # a good fit (ArduPilot accepts below COMPASS_CAL_FIT, 16 by default)
MAG_OFFSETS = (14.0, -9.0, 22.0)  # mGauss: the simulated board's hard iron
CRITICAL, NOTICE, INFO = 2, 5, 6
Handler = Callable[[tuple[float, ...], float], Reply]


@dataclass(slots=True)
class _MagCal:
    started_s: float
    autosave: bool
    autoreboot: bool
    delay_s: float
    done: bool = False
    saved: bool = False
    next_progress_s: float = 0.0


class Calibrations:
    """The calibration commands of one vehicle; `service(now_s)` runs what takes time."""

    def __init__(
        self,
        personality: Personality,
        mav: mavlink2.MAVLink,
        *,
        send: Callable[[object], None],
        statustext: Callable[[int, str], None],
        state: Callable[[], VehicleState],
        reboot: Callable[[], None],
    ) -> None:
        self._px4 = personality is Personality.PX4
        self._mav = mav
        self._send = send
        self._text = statustext
        self._state = state
        self._reboot = reboot
        self.accel_step = 0  # six-point: 1..6 the position asked for; 0 none running
        self._sample_until: float | None = None
        self._next_request_s = 0.0
        self._snoop_acks = True  # until the GCS answers with ACCELCAL_VEHICLE_POS
        self.mag: _MagCal | None = None
        self._px4_job: tuple[str, float] | None = None  # (kind, end time)
        self.saved_mag_offsets: tuple[float, float, float] | None = None
        self.handlers: dict[int, Handler] = {CMD_PREFLIGHT_CALIBRATION: self._preflight}
        if not self._px4:
            self.handlers |= {
                CMD_DO_START_MAG_CAL: self._start_mag,
                CMD_DO_ACCEPT_MAG_CAL: self._accept_mag,
                CMD_DO_CANCEL_MAG_CAL: self._cancel_mag,
                CMD_ACCELCAL_VEHICLE_POS: self._vehicle_pos,
            }

    # ---- PREFLIGHT_CALIBRATION ---------------------------------------------------------------

    def _preflight(self, p: tuple[float, ...], now_s: float) -> Reply:
        if self._state().armed:
            if self._px4:
                return Reply(DENIED, "[cal] calibration denied: system armed")
            self._text(NOTICE, "Disarm to allow calibration")
            return Reply(FAILED)
        return self._px4_preflight(p, now_s) if self._px4 else self._ardupilot_preflight(p, now_s)

    def _ardupilot_preflight(self, p: tuple[float, ...], now_s: float) -> Reply:
        p5 = int(p[4]) if math.isfinite(p[4]) else 0
        if p[0] == 1.0:
            return Reply(ACCEPTED)  # gyro offsets: the ACK is the whole answer, as ArduPilot's
        if p[2] == 1.0:
            self._text(INFO, "Updating barometer calibration")
            self._text(INFO, "Barometer calibration complete")
            return Reply(ACCEPTED)
        if p5 == 1:
            self.accel_step = 1
            self._sample_until = None
            self._snoop_acks = True
            self._prompt(now_s)
            return Reply(ACCEPTED)
        if p5 == 2:
            return self._level()
        if p5 in {4, FORCE_SAVE} or p[1] == FORCE_SAVE:
            return Reply(ACCEPTED)
        return Reply(UNSUPPORTED, "Calibration: not one ArduCopter runs here (compass: MAG_CAL)")

    def _level(self) -> Reply:
        roll, pitch, _ = self._state().attitude_rpy_rad
        roll_deg, pitch_deg = math.degrees(roll), math.degrees(pitch)
        if max(abs(roll_deg), abs(pitch_deg)) > TRIM_LIMIT_DEG:
            self._text(INFO, "trim over maximum of 10 degrees")
            return Reply(FAILED)
        self._text(INFO, f"Trim OK: roll={roll_deg:.2f} pitch={pitch_deg:.2f} yaw=0.00")
        return Reply(ACCEPTED)

    def _px4_preflight(self, p: tuple[float, ...], now_s: float) -> Reply:
        kinds = (
            (p[0] == 1.0, "gyro"),
            (p[1] == 1.0, "mag"),
            (p[2] == 1.0, "baro"),
            (p[4] == 1.0, "accel"),
            (p[4] == 2.0, "level"),
        )
        kind = next((name for wanted, name in kinds if wanted), None)
        if kind is None:
            return Reply(UNSUPPORTED, "[cal] calibration not supported")
        if self._px4_job is not None:
            return Reply(DENIED, "[cal] calibration already running")
        self._text(INFO, f"[cal] calibration started: 2 {kind}")
        self._px4_job = (kind, now_s + PX4_CAL_S)
        return Reply(ACCEPTED)

    # ---- six-point accelerometer -------------------------------------------------------------

    def _prompt(self, now_s: float) -> None:
        self._text(CRITICAL, f"Place vehicle {POSITIONS[self.accel_step - 1]} and press any key.")
        self._request_position(self.accel_step, now_s)

    def _request_position(self, position: int, now_s: float) -> None:
        self._send(
            self._mav.command_long_encode(
                0, 0, CMD_ACCELCAL_VEHICLE_POS, 0, float(position), 0, 0, 0, 0, 0, 0
            )
        )
        self._next_request_s = now_s + POSITION_REQUEST_S

    def _waiting(self) -> bool:
        return self.accel_step > 0 and self._sample_until is None

    def _vehicle_pos(self, p: tuple[float, ...], now_s: float) -> Reply:
        self._snoop_acks = False
        if self._waiting() and p[0] == float(self.accel_step):
            self._sample_until = now_s + SAMPLE_S
            return Reply(ACCEPTED)
        return Reply(FAILED)

    def on_command_ack(self, now_s: float) -> None:
        """A ground station's COMMAND_ACK: how GCSs before ArduPilot 4 say "placed"."""
        if self._snoop_acks and self._waiting():
            self._sample_until = now_s + SAMPLE_S

    def _sampled(self, now_s: float) -> None:
        self._sample_until = None
        if self.accel_step < len(POSITIONS):
            self.accel_step += 1
            self._prompt(now_s)
            return
        self.accel_step = 0
        self._text(CRITICAL, "Calibration successful")
        self._request_position(POS_SUCCESS, now_s)

    # ---- compass (ArduCopter) ----------------------------------------------------------------

    def _start_mag(self, p: tuple[float, ...], now_s: float) -> Reply:
        if self._state().armed:
            self._text(NOTICE, "Disarm for compass calibration")
            return Reply(FAILED)
        if not (math.isfinite(p[0]) and 0 <= p[0] <= 255):
            return Reply(FAILED, "MagCal: bad compass mask")
        delay = p[3] if math.isfinite(p[3]) and p[3] > 0 else 0.0
        self.mag = _MagCal(now_s, p[2] != 0, p[4] != 0, delay, next_progress_s=now_s)
        return Reply(ACCEPTED)

    def _accept_mag(self, p: tuple[float, ...], now_s: float) -> Reply:
        if self.mag is None or not self.mag.done:
            return Reply(FAILED, "MagCal: no finished calibration to accept")
        self._save_mag()
        return Reply(ACCEPTED)

    def _cancel_mag(self, p: tuple[float, ...], now_s: float) -> Reply:
        self.mag = None
        return Reply(ACCEPTED)

    def _mag_service(self, mag: _MagCal, now_s: float) -> None:
        elapsed = now_s - mag.started_s - mag.delay_s
        if mag.done or now_s < mag.next_progress_s:
            return
        mag.next_progress_s = now_s + MAG_PROGRESS_S
        pct = 0 if elapsed < 0 else min(100, int(100 * elapsed / MAG_CAL_S))
        if pct < 100:
            status = (
                mavlink2.MAG_CAL_WAITING_TO_START
                if elapsed < 0
                else mavlink2.MAG_CAL_RUNNING_STEP_ONE
                if pct < 50
                else mavlink2.MAG_CAL_RUNNING_STEP_TWO
            )
            self._send(
                self._mav.mag_cal_progress_encode(0, 1, status, 1, pct, [0] * 10, 0.0, 0.0, 0.0)
            )
            return
        mag.done = True
        self._send(
            self._mav.mag_cal_report_encode(
                0, 1, mavlink2.MAG_CAL_SUCCESS, int(mag.autosave), MAG_FITNESS,
                *MAG_OFFSETS, 1.0, 1.0, 1.0, 0.0, 0.0, 0.0, 0.0, 0, 0, 1.0,
            )
        )  # fmt: skip
        if mag.autosave:
            self._save_mag()

    def _save_mag(self) -> None:
        """Store the offsets (again: accepting an autosaved result is ACCEPTED, as ArduPilot's)."""
        mag = self.mag
        if mag is None or mag.saved:
            return
        mag.saved = True
        self.saved_mag_offsets = MAG_OFFSETS
        if mag.autoreboot:
            self._reboot()

    # ---- time --------------------------------------------------------------------------------

    def service(self, now_s: float) -> None:
        """Finish samples, re-send the position asked for, run the compass and PX4 jobs."""
        if not (self.accel_step or self.mag or self._px4_job):
            return  # none runs (a sample is only ever taken during a six-point calibration)
        if self._sample_until is not None and now_s >= self._sample_until:
            self._sampled(now_s)
        elif self._waiting() and now_s >= self._next_request_s:
            self._request_position(self.accel_step, now_s)
        if self.mag is not None:
            self._mag_service(self.mag, now_s)
        if self._px4_job is not None and now_s >= self._px4_job[1]:
            kind = self._px4_job[0]
            self._px4_job = None
            self._text(INFO, "[cal] progress <100>")
            self._text(INFO, f"[cal] calibration done: {kind}")

    def reset(self) -> None:
        """Abandon whatever runs (a reboot or a sim reset)."""
        self.accel_step = 0
        self._sample_until = None
        self.mag = None
        self._px4_job = None
