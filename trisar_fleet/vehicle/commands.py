"""Checks of every command a ground station can send, returning Accepted or Refused(reason).

Pure: reads the autopilot's state and parameters and, when a command is allowed, drives the
autopilot's transitions. A refusal changes nothing. Reasons read like ArduPilot's
("PreArm: battery low 12.0% < 25.0%"); `temporary` marks what may succeed later.
"""

from __future__ import annotations

import math

from trisar_fleet.contract.personality import FlightMode
from trisar_fleet.vehicle.autopilot import Autopilot
from trisar_fleet.vehicle.types import Accepted, CommandOutcome, Refused, VelocitySetpoint

ACCEPTED = Accepted()
MAX_YAW_RATE_INPUT_RAD_S = 20.0
ARMABLE_MODES = (FlightMode.MANUAL, FlightMode.GUIDED, FlightMode.HOLD, FlightMode.TAKEOFF)


def arm(ap: Autopilot, battery_pct: float, force: bool) -> CommandOutcome:
    """Arm after the pre-arm checks (force skips them)."""
    if ap.armed:
        return ACCEPTED
    if not force:
        refusal = prearm_failure(ap, battery_pct)
        if refusal is not None:
            return refusal
    ap.set_armed(True, "forced" if force else "command")
    return ACCEPTED


def prearm_failure(ap: Autopilot, battery_pct: float) -> Refused | None:
    """Return why the vehicle may not arm now, or None when it may."""
    v = ap.params.values
    settle = v["ARM_SETTLE_S"] - (ap.nav.sim_time_s - ap.boot_time_s)
    if settle > 0.0:
        return Refused(f"PreArm: not ready, settling ({settle:.1f} s left)", temporary=True)
    if ap.mode not in ARMABLE_MODES:
        return Refused(f"PreArm: mode {ap.mode.name} not armable", temporary=False)
    if not ap.landed:
        return Refused("PreArm: not on the ground", temporary=True)
    roll, pitch, _ = ap.nav.attitude_rpy_rad
    tilt = math.degrees(math.acos(max(-1.0, min(1.0, math.cos(roll) * math.cos(pitch)))))
    if tilt > v["ARM_MAX_TILT"]:
        return Refused(f"PreArm: not level ({tilt:.0f} deg > {v['ARM_MAX_TILT']:.0f})", True)
    if battery_pct < v["BATT_ARM_PCT"]:
        return Refused(f"PreArm: battery low {battery_pct:.1f}% < {v['BATT_ARM_PCT']:.1f}%")
    return None


def disarm(ap: Autopilot, force: bool) -> CommandOutcome:
    """Disarm on the ground; in flight only when forced (the vehicle then falls)."""
    if not ap.armed:
        return ACCEPTED
    if not ap.landed and not force:
        return Refused("Disarm: vehicle is flying (force to cut motors)", temporary=True)
    ap.set_armed(False, "forced" if force else "command")
    return ACCEPTED


def set_mode(ap: Autopilot, mode: FlightMode) -> CommandOutcome:
    """Change flight mode where it makes sense (module doc of autopilot for TAKEOFF)."""
    if mode is ap.mode:
        return ACCEPTED
    flying = ap.armed and not ap.landed
    if mode is FlightMode.MANUAL and flying:
        return Refused("Mode MANUAL: no RC input, refused in flight", temporary=False)
    if mode is FlightMode.TAKEOFF:
        return takeoff(ap, ap.params.values["TKOFF_ALT"])
    if mode is FlightMode.RTL and not flying:
        return Refused("Mode RTL: not flying", temporary=True)
    ap.enter_mode(mode, "command")
    return ACCEPTED


def takeoff(ap: Autopilot, alt_m: float) -> CommandOutcome:
    """Climb to alt_m above home; needs armed, on the ground, and GUIDED/MANUAL/HOLD/TAKEOFF."""
    if not math.isfinite(alt_m) or not 0.5 <= alt_m <= 500.0:
        return Refused(f"Takeoff: altitude {alt_m} m outside [0.5, 500]")
    fence = ap.geofence if ap.params.values["FENCE_ENABLE"] else None
    if fence is not None and ap.home_enu_m[2] + alt_m > fence.max_enu_m[2]:
        return Refused(f"Takeoff: {alt_m:.1f} m is above the geofence ceiling")
    if not ap.armed:
        return Refused("Takeoff: not armed", temporary=True)
    if ap.mode is FlightMode.TAKEOFF:
        return ACCEPTED
    if not ap.landed:
        return Refused("Takeoff: already flying", temporary=False)
    if ap.mode in (FlightMode.LAND, FlightMode.RTL):
        return Refused(f"Takeoff: not in mode {ap.mode.name}", temporary=False)
    ap.start_takeoff(alt_m)
    return ACCEPTED


def set_velocity(ap: Autopilot, sp: VelocitySetpoint) -> CommandOutcome:
    """Take a GUIDED velocity setpoint after checking it is finite and plausible."""
    bad = setpoint_failure(sp, ap.params.values["SP_ABSURD"])
    if bad is not None:
        return bad
    if ap.mode is not FlightMode.GUIDED:
        return Refused(f"Setpoint: not in GUIDED (mode {ap.mode.name})", temporary=True)
    ap.accept_setpoint(sp)
    return ACCEPTED


def setpoint_failure(sp: VelocitySetpoint, absurd_m_s: float) -> Refused | None:
    """Return why a setpoint is unusable (non-finite or absurd), or None."""
    vel = sp.vel_enu_m_s
    if len(vel) != 3 or not all(math.isfinite(c) for c in vel):
        return Refused(f"Setpoint: velocity {vel} is not finite")
    speed = math.sqrt(sum(c * c for c in vel))
    if speed > absurd_m_s:
        return Refused(f"Setpoint: speed {speed:.3g} m/s is absurd (> {absurd_m_s:.0f})")
    if sp.yaw_enu_rad is not None and not math.isfinite(sp.yaw_enu_rad):
        return Refused(f"Setpoint: yaw {sp.yaw_enu_rad} is not finite")
    rate = sp.yaw_rate_rad_s
    if rate is not None and not (math.isfinite(rate) and abs(rate) <= MAX_YAW_RATE_INPUT_RAD_S):
        return Refused(f"Setpoint: yaw rate {rate} rad/s is not usable")
    return None
