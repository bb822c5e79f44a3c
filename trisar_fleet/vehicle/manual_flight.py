"""The stick-flown modes, the radio failsafe and the arming gesture (docs/manual-flight.md).

Mixed into `autopilot.Autopilot`; `self` is always the Autopilot. The RC input (`rc.RcInput`)
gives the sticks, `manual` maps them, and the autopilot's own loops fly the result:

- MANUAL (ArduCopter STABILIZE, PX4 MANUAL/STABILIZED): lean angles, yaw rate, thrust;
- ALT_HOLD (ALTCTL): lean angles and yaw rate, the throttle's climb rate on the altitude hold;
- POSCTL (LOITER, PX4 POSCTL): the sticks' velocity, braking to a held point when centred;
- POSHOLD: lean angles while deflected, then brake and hold the point.

Heading is held while the yaw stick is centred. On the ground the motors idle until the throttle
asks to climb (thrust above hover in MANUAL).

Radio failsafe, by the personality's rules: ArduCopter's fires while armed when the channels
have no valid input (the transmitter off by SIM_RC_FAIL and no override) or the throttle is below
FS_THR_VALUE, and acts by FS_THR_ENABLE; PX4's fires in a stick mode when manual control that was
flying stops for COM_RC_LOSS_T, and acts by NAV_RCL_ACT. Both clear when input comes back.
"""

from __future__ import annotations

import enum
from typing import TYPE_CHECKING

from trisar_fleet.contract.personality import STICK_MODES, FlightMode
from trisar_fleet.vehicle import manual
from trisar_fleet.vehicle.control import GRAVITY_M_S2, AttitudeCommand
from trisar_fleet.vehicle.failsafe import FailsafeTrigger
from trisar_fleet.vehicle.params import FailsafeAction
from trisar_fleet.vehicle.rc import (
    NEUTRAL_STICKS,
    RcInput,
    RcStyle,
    Sticks,
    TransmitterFault,
    sticks_from_channels,
)
from trisar_fleet.vehicle.types import Severity

if TYPE_CHECKING:
    from trisar_fleet.vehicle.autopilot import Autopilot

GESTURE_YAW = 0.9  # yaw stick beyond this (ArduPilot: 4000 of 4500 centidegrees)
GESTURE_HOLD_S = {RcStyle.ARDUPILOT: 2.0, RcStyle.PX4: 1.0}  # ArduCopter 2 s, PX4 COM_RC_ARM_HYST
_PX4_STYLE = RcStyle.PX4  # every control period reads it, bound once (see personality.MODE_AUTO)
MANUAL_IDLE_THROTTLE = 0.05
_FS_THR_ACTION = {
    0: FailsafeAction.NONE,
    1: FailsafeAction.RTL,
    2: FailsafeAction.RTL,  # and AUTO goes on
    3: FailsafeAction.LAND,
    4: FailsafeAction.RTL,  # SmartRTL or RTL: there is no SmartRTL here
    5: FailsafeAction.LAND,  # SmartRTL or land
    6: FailsafeAction.RTL,  # DO_LAND_START or RTL
    7: FailsafeAction.HOLD,  # brake or land
}
_NAV_RCL_ACTION = {
    0: FailsafeAction.NONE,
    1: FailsafeAction.HOLD,
    2: FailsafeAction.RTL,
    3: FailsafeAction.LAND,
}


class Gesture(enum.Enum):
    """What a stick gesture held long enough asks for."""

    ARM = "arm"
    DISARM = "disarm"


def fs_thr_action(fs_thr_enable: int, mode: FlightMode) -> FailsafeAction:
    """Return what ArduCopter's radio failsafe does for FS_THR_ENABLE in this mode."""
    if fs_thr_enable == 2 and mode is FlightMode.AUTO:
        return FailsafeAction.NONE
    return _FS_THR_ACTION.get(fs_thr_enable, FailsafeAction.LAND)


class ManualFlight:
    """The stick part of the autopilot; `self` is always the Autopilot."""

    def _init_manual(self) -> None:
        self.rc = RcInput()
        self.boot_mode = FlightMode.MANUAL
        self.gesture: Gesture | None = None  # set when a gesture completes; the vehicle acts

    def _boot_manual(self) -> None:
        self.rc.reset()
        self._rc_key: tuple[int, int, float | None] | None = None
        self._rc_now: tuple[list[int], Sticks | None, int] = ([], None, 0)
        self._rc_failsafe = False
        self._gesture_s = 0.0
        self._pilot_climbing = False
        self._pilot_climb = 0.0

    # ----- the channels ------------------------------------------------------------------------
    def rc_timeout_s(self: Autopilot) -> float:
        """Return how long an override holds: RC_OVERRIDE_TIME, or PX4's COM_RC_LOSS_T."""
        v = self.params.values
        return v["COM_RC_LOSS_T"] if self.rc.style is RcStyle.PX4 else v["RC_OVERRIDE_TIME"]

    def _read_rc(self: Autopilot) -> tuple[list[int], Sticks | None, int]:
        """Return (channels, sticks, throttle PWM) now, worked out once per change or period."""
        rc, params = self.rc, self.params
        key = (rc.version, params.version, self.nav.sim_time_s if rc.active else None)
        if key != self._rc_key:
            v = params.values
            fault = TransmitterFault(int(v["SIM_RC_FAIL"]))
            now, timeout = self.nav.sim_time_s, self.rc_timeout_s()
            throttle = self.stick_channel("throttle")
            channels = rc.channels(now, timeout, fault, throttle)
            self._rc_now = (channels, sticks_from_channels(channels, v), channels[throttle - 1])
            self._rc_key = (rc.version, params.version, now if rc.active else None)
        return self._rc_now

    def rc_channels(self: Autopilot) -> list[int]:
        """Return every channel's PWM now (0: no value)."""
        return list(self._read_rc()[0])

    def sticks(self: Autopilot) -> Sticks | None:
        """Return the sticks now; None when the channels have no valid input."""
        return self._read_rc()[1]

    def stick_channel(self: Autopilot, axis: str) -> int:
        """Return the channel (1-based) of a stick by RCMAP_*."""
        return int(self.params.values[f"RCMAP_{axis.upper()}"])

    def rc_prearm_failure(self: Autopilot) -> str | None:
        """Return why the RC input forbids arming now (ArduCopter's RC checks), or None."""
        if self.rc.style is RcStyle.PX4:
            return None
        sticks = self.sticks()
        if sticks is None:
            return "PreArm: RC not found (no transmitter, no override)"
        throttle_pwm = self._read_rc()[2]
        if throttle_pwm < self.params.values["FS_THR_VALUE"]:
            return f"PreArm: radio failsafe, throttle {throttle_pwm} < FS_THR_VALUE"
        if self.mode is FlightMode.MANUAL and sticks.throttle > MANUAL_IDLE_THROTTLE:
            return "PreArm: throttle too high"
        return None

    # ----- failsafe and gestures ---------------------------------------------------------------
    def _watch_sticks(self: Autopilot, dt_s: float) -> None:
        """Run the radio failsafe and the arming gesture (every period, armed or not)."""
        text = self._rc_lost()
        px4_elsewhere = self.rc.style is _PX4_STYLE and self.mode not in STICK_MODES
        if text is not None and not self._rc_failsafe and not px4_elsewhere:
            self._rc_failsafe = True
            if self.armed:
                trig = FailsafeTrigger("radio", self._rc_action(), Severity.CRITICAL, text)
                self._apply_failsafe(trig)
        elif text is None and self._rc_failsafe:
            self._rc_failsafe = False
            self.emit(Severity.NOTICE, "Radio failsafe cleared")
        self._watch_gesture(dt_s)

    def _rc_lost(self: Autopilot) -> str | None:
        """Return the failsafe's text when the radio input is lost now, else None."""
        v = self.params.values
        if self.rc.style is _PX4_STYLE:
            lost = self.rc.input_lost(self.nav.sim_time_s, v["COM_RC_LOSS_T"])
            return "Failsafe: manual control lost" if lost else None
        throttle_pwm = self._read_rc()[2]
        if throttle_pwm == 0:
            return "Radio failsafe: no RC input"
        if throttle_pwm < v["FS_THR_VALUE"]:
            return f"Radio failsafe: throttle {throttle_pwm}"
        return None

    def _rc_action(self: Autopilot) -> FailsafeAction:
        v = self.params.values
        if self.rc.style is RcStyle.PX4:
            return _NAV_RCL_ACTION[int(v["NAV_RCL_ACT"])]
        return fs_thr_action(int(v["FS_THR_ENABLE"]), self.mode)

    def _watch_gesture(self: Autopilot, dt_s: float) -> None:
        """Throttle down and yaw right held (ARMING_RUDDER): arm; yaw left: disarm (stick modes)."""
        wanted: Gesture | None = None
        on_ground = self.landed and self.mode in STICK_MODES  # not in GUIDED, not in AUTO
        option = int(self.params.values["ARMING_RUDDER"]) if on_ground else 0
        sticks = self.sticks() if option else None
        if sticks is not None and sticks.throttle == 0.0:
            if not self.armed and sticks.yaw > GESTURE_YAW:
                wanted = Gesture.ARM
            elif self.armed and option == 2 and sticks.yaw < -GESTURE_YAW:
                wanted = Gesture.DISARM
        if wanted is None:
            self._gesture_s = 0.0
            return
        self._gesture_s += dt_s
        if self._gesture_s >= GESTURE_HOLD_S[self.rc.style]:
            self._gesture_s = 0.0
            self.gesture = wanted

    # ----- flying the sticks -------------------------------------------------------------------
    def _stick_command(self: Autopilot, dt_s: float) -> AttitudeCommand | None:
        """Fly the current stick mode for one period; None to idle on the ground."""
        v = self.params.values
        sticks = self.sticks() or NEUTRAL_STICKS
        mode = self.mode
        if mode is FlightMode.MANUAL:
            return self._stabilize(sticks)
        climb = manual.climb_rate(sticks.throttle, v["THR_DZ"], v["SPD_MAX_UP"], v["SPD_MAX_DN"])
        if climb == 0.0 and self._pilot_climb != 0.0:  # the stick is back in the deadzone:
            self._z_target = self._stopping_z()  # hold where the climb can stop, no overshoot
        self._pilot_climb = climb
        self._pilot_climbing = climb > 0.0
        if self.landed and climb <= 0.0:
            self._latch_targets()
            self._vel_ctrl.reset()
            return None
        yaw_rate = self._stick_yaw_rate(sticks)
        vz = self._z_velocity(climb, dt_s)
        deflected = sticks.roll != 0.0 or sticks.pitch != 0.0
        if mode is FlightMode.ALT_HOLD or (mode is FlightMode.POSHOLD and deflected):
            self._hold_xy = None
            return self._lean_with_climb(dt_s, sticks, vz, yaw_rate)
        if mode is FlightMode.POSCTL and deflected:
            self._hold_xy = None
            ve, vn = manual.body_velocity_enu(sticks, self.yaw_ned_rad, v["MAN_SPD_XY"])
        else:
            ve, vn = self._hold_xy_velocity()
        return self._fly_velocity(dt_s, (ve, vn, vz), yaw_rate)

    def _stick_yaw_rate(self: Autopilot, sticks: Sticks) -> float:
        """Yaw stick rate when deflected (the heading target follows), else hold the heading."""
        if sticks.yaw == 0.0:
            return self._yaw_rate()
        self._yaw_target = self.yaw_ned_rad
        return manual.yaw_rate(sticks, self.gains.yaw_rate_max_rad_s)

    def _stabilize(self: Autopilot, sticks: Sticks) -> AttitudeCommand | None:
        """STABILIZE: thrust straight from the throttle, hover at mid stick."""
        hover = self.mass_kg * GRAVITY_M_S2 / self.thrust_max_n
        frac = manual.thrust_fraction(sticks.throttle, hover)
        self._pilot_climbing = frac > hover
        self._latch_targets()  # a switch to another mode holds from here
        if self.landed and (frac <= hover or sticks.throttle <= MANUAL_IDLE_THROTTLE):
            self._vel_ctrl.reset()
            if sticks.throttle <= MANUAL_IDLE_THROTTLE:
                return None
            return AttitudeCommand(0.0, 0.0, 0.0, frac * self.thrust_max_n)  # spinning, level
        roll, pitch = manual.lean_angles(sticks, self.gains.tilt_max_rad)
        thrust = manual.tilted_thrust_n(frac * self.thrust_max_n, roll, pitch, self.thrust_max_n)
        rate = manual.yaw_rate(sticks, self.gains.yaw_rate_max_rad_s)
        return AttitudeCommand(roll, pitch, rate, thrust)

    def _lean_with_climb(
        self: Autopilot, dt_s: float, sticks: Sticks, vz_m_s: float, yaw_rate: float
    ) -> AttitudeCommand:
        """Lean angles from the sticks, thrust from the climb-rate loop."""
        vel = self.nav.vel_enu_m_s
        self._vel_ctrl.i_xy = [0.0, 0.0]  # the horizontal loop is not flying
        az = self._vel_ctrl.update(dt_s, (vel[0], vel[1], vz_m_s), vel, self.gains)[2]
        roll, pitch = manual.lean_angles(sticks, self.gains.tilt_max_rad)
        lift = self.mass_kg * max(GRAVITY_M_S2 + az, 0.1 * GRAVITY_M_S2)
        thrust = manual.tilted_thrust_n(lift, roll, pitch, self.thrust_max_n)
        return AttitudeCommand(roll, pitch, yaw_rate, thrust)

    def pilot_descending(self) -> bool:
        """Return whether the sticks are not asking to climb (touchdown may be declared)."""
        return not self._pilot_climbing
