"""Checks of every command a ground station can send, returning Accepted or Refused(reason).

Pure: reads the autopilot's state and parameters and, when a command is allowed, drives the
autopilot's transitions. A refusal changes nothing. Reasons read like ArduPilot's
("PreArm: battery low 12.0% < 25.0%"); `temporary` marks what may succeed later.
"""

from __future__ import annotations

import math

from trisar_fleet.contract.frames import yaw_ned_to_enu
from trisar_fleet.contract.personality import MODE_GUIDED, STICK_MODES, FlightMode
from trisar_fleet.vehicle.autopilot import Autopilot
from trisar_fleet.vehicle.mission import MissionItem, MissionRefusal, MissionResult, MissionType
from trisar_fleet.vehicle.types import (
    Accepted,
    CommandOutcome,
    PositionTarget,
    Refused,
    Severity,
    Vec3,
    VelocitySetpoint,
)

ACCEPTED = Accepted()
MAX_YAW_RATE_INPUT_RAD_S = 20.0
MAX_COORD_M = 1e6  # a local position farther than 1000 km is a corrupt message
MAX_COMMAND_SPEED_M_S = 50.0
ARMABLE_MODES = (
    *STICK_MODES,
    FlightMode.GUIDED,
    FlightMode.HOLD,
    FlightMode.TAKEOFF,
    FlightMode.AUTO,
)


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
    rc = ap.rc_prearm_failure()
    return None if rc is None else Refused(rc, temporary=True)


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
    if mode is FlightMode.TAKEOFF:
        return takeoff(ap, ap.params.values["TKOFF_ALT"])
    if mode is FlightMode.RTL and not flying:
        return Refused("Mode RTL: not flying", temporary=True)
    if mode is FlightMode.AUTO and not ap.cursor.has_nav():
        return Refused("Mode AUTO: no mission to fly", temporary=True)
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


def fly_velocity(ap: Autopilot, sp: VelocitySetpoint) -> CommandOutcome:
    """Take a velocity setpoint setpoint_failure has passed, in GUIDED only.

    The check is the caller's (Vehicle.set_velocity), which also reports a bad setpoint.
    """
    if ap.mode is not MODE_GUIDED:
        return Refused(f"Setpoint: not in GUIDED (mode {ap.mode.name})", temporary=True)
    ap.accept_setpoint(sp)
    return ACCEPTED


def setpoint_failure(sp: VelocitySetpoint, absurd_m_s: float) -> Refused | None:
    """Return why a setpoint is unusable (non-finite or absurd), or None."""
    vel = sp.vel_enu_m_s
    if len(vel) != 3 or not all(map(math.isfinite, vel)):
        return Refused(f"Setpoint: velocity {vel} is not finite")
    ve, vn, vu = vel
    speed = math.sqrt(ve * ve + vn * vn + vu * vu)
    if speed > absurd_m_s:
        return Refused(f"Setpoint: speed {speed:.3g} m/s is absurd (> {absurd_m_s:.0f})")
    if sp.yaw_enu_rad is not None and not math.isfinite(sp.yaw_enu_rad):
        return Refused(f"Setpoint: yaw {sp.yaw_enu_rad} is not finite")
    rate = sp.yaw_rate_rad_s
    if rate is not None and not (math.isfinite(rate) and abs(rate) <= MAX_YAW_RATE_INPUT_RAD_S):
        return Refused(f"Setpoint: yaw rate {rate} rad/s is not usable")
    return None


def fly_target(ap: Autopilot, target: PositionTarget) -> CommandOutcome:
    """Take a target target_failure has passed, in GUIDED only (it may end a guided take-off).

    The check is the caller's (Vehicle.set_target), which also reports a bad target.
    """
    _end_guided_takeoff(ap)
    if ap.mode is not MODE_GUIDED:
        return Refused(f"Setpoint: not in GUIDED (mode {ap.mode.name})", temporary=True)
    ap.accept_setpoint(target)
    return ACCEPTED


def _end_guided_takeoff(ap: Autopilot) -> None:
    """A position target ends a guided take-off once airborne, as ArduCopter lets it."""
    if ap.mode is FlightMode.TAKEOFF and ap.guided_take_off and not ap.landed:
        ap.enter_mode(FlightMode.GUIDED, "position target during take-off")


def target_failure(target: PositionTarget, absurd_m_s: float) -> Refused | None:
    """Return why a position target is unusable (non-finite, absurd), or None."""
    for name, vec in (("position", target.pos_enu_m), ("acceleration", target.accel_enu_m_s2)):
        if vec is not None and not all(math.isfinite(c) and abs(c) < MAX_COORD_M for c in vec):
            return Refused(f"Setpoint: {name} {vec} is not usable")
    vel = target.vel_enu_m_s or (0.0, 0.0, 0.0)
    sp = VelocitySetpoint(vel, target.yaw_enu_rad, target.yaw_rate_rad_s)
    return setpoint_failure(sp, absurd_m_s)


def _flying(ap: Autopilot, what: str) -> Refused | None:
    if not ap.armed or ap.landed:
        return Refused(f"{what}: not flying", temporary=True)
    return None


def _position_failure(pos_enu_m: Vec3, what: str) -> Refused | None:
    if not all(math.isfinite(c) and abs(c) < MAX_COORD_M for c in pos_enu_m):
        return Refused(f"{what}: position {pos_enu_m} is not usable")
    return None


def goto(ap: Autopilot, pos_enu_m: Vec3, yaw_ned_rad: float | None = None) -> CommandOutcome:
    """Fly to a position in GUIDED and hold it (ArduCopter's guided goto)."""
    bad = _position_failure(pos_enu_m, "Goto") or _flying(ap, "Goto")
    if bad is not None:
        return bad
    _end_guided_takeoff(ap)
    if ap.mode is not FlightMode.GUIDED:
        return Refused(f"Goto: not in GUIDED (mode {ap.mode.name})", temporary=True)
    yaw_enu = None if yaw_ned_rad is None else yaw_ned_to_enu(yaw_ned_rad)
    ap.accept_setpoint(PositionTarget(pos_enu_m=pos_enu_m, yaw_enu_rad=yaw_enu))
    return ACCEPTED


def hold_at(ap: Autopilot, pos_enu_m: Vec3, yaw_ned_rad: float | None = None) -> CommandOutcome:
    """Fly to a position in HOLD and stay there (PX4's reposition)."""
    bad = _position_failure(pos_enu_m, "Reposition") or _flying(ap, "Reposition")
    if bad is not None:
        return bad
    ap.hold_at(pos_enu_m, yaw_ned_rad)
    return ACCEPTED


def change_speed(ap: Autopilot, speed_type: float, speed_m_s: float) -> CommandOutcome:
    """Apply DO_CHANGE_SPEED to this mode's speeds (-1: no change, 0 or -2: the default)."""
    if not math.isfinite(speed_m_s) or speed_m_s > MAX_COMMAND_SPEED_M_S or speed_m_s < -2.0:
        return Refused(f"Speed: {speed_m_s} m/s is not usable")
    ap.speed_override().apply(speed_type, speed_m_s)
    return ACCEPTED


def condition_yaw(
    ap: Autopilot, angle_deg: float, direction: float, relative: bool
) -> CommandOutcome:
    """Turn to a heading (absolute, or relative in the given direction: 1 cw, -1 ccw)."""
    if not math.isfinite(angle_deg) or not math.isfinite(direction):
        return Refused(f"Yaw: angle {angle_deg} / direction {direction} is not usable")
    bad = _flying(ap, "Yaw")
    if bad is not None:
        return bad
    angle = math.radians(angle_deg)
    if relative:
        angle = ap.yaw_ned_rad + (-angle if direction < 0 else angle)
    ap.set_yaw_target(angle)
    return ACCEPTED


def set_home(ap: Autopilot, pos_enu_m: Vec3 | None) -> CommandOutcome:
    """Move home (RTL's destination, relative altitudes' zero); None: where the vehicle is."""
    pos = ap.nav.pos_enu_m if pos_enu_m is None else pos_enu_m
    bad = _position_failure(pos, "Home")
    if bad is not None:
        return bad
    ap.home_enu_m = pos
    ap.emit(Severity.INFO, f"Home set to ({pos[0]:.1f}, {pos[1]:.1f}, {pos[2]:.1f}) m")
    return ACCEPTED


def mission_changes_denied(ap: Autopilot, mission_type: MissionType) -> Refused | None:
    """Return why the mission may not be replaced or cleared now (it flies), or None."""
    flying_it = ap.mode is FlightMode.AUTO and ap.armed and not ap.landed
    if mission_type is MissionType.MISSION and flying_it:
        return Refused("Mission: flying it in AUTO; switch mode before changing it")
    return None


def store_mission(
    ap: Autopilot, mission_type: MissionType, items: list[MissionItem]
) -> MissionRefusal | None:
    """Replace one stored list after its checks; a refusal leaves everything as it was."""
    denied = mission_changes_denied(ap, mission_type)
    if denied is not None:
        return MissionRefusal(MissionResult.DENIED, denied.reason)
    first = ap.cursor.first_seq if mission_type is MissionType.MISSION else 0
    refusal = ap.missions.replace(mission_type, items, first)
    if refusal is None and mission_type is MissionType.MISSION:
        ap.load_mission()
    return refusal


def clear_mission(ap: Autopilot, mission_type: MissionType | None) -> MissionRefusal | None:
    """Clear one stored list (None: all), unless the mission flies."""
    for kind in MissionType if mission_type is None else (mission_type,):
        denied = mission_changes_denied(ap, kind)
        if denied is not None:
            return MissionRefusal(MissionResult.DENIED, denied.reason)
    ap.missions.clear(mission_type)
    ap.load_mission()
    return None


def set_mission_current(ap: Autopilot, seq: int) -> CommandOutcome:
    """Make item seq the current one (flown next in AUTO)."""
    if not ap.cursor.set_current(seq):
        return Refused(f"Mission: no item {seq} (of {len(ap.cursor.items)})")
    ap.emit(Severity.INFO, f"Mission: current item {seq}")
    return ACCEPTED


def start_mission(ap: Autopilot, first_seq: int) -> CommandOutcome:
    """MISSION_START: from first_seq (0: the first item, or where it was) in AUTO."""
    if first_seq > 0:
        outcome = set_mission_current(ap, first_seq)
        if isinstance(outcome, Refused):
            return outcome
    return set_mode(ap, FlightMode.AUTO)
