"""Stick mapping of the stick-flown modes: sticks -> lean angles, yaw rate, thrust, climb, velocity.

Pure maths on normalised `rc.Sticks` (docs/manual-flight.md#what-the-sticks-do), the targets the
vehicle's controllers already take:

- roll / pitch sticks -> lean angles up to ANGLE_MAX (STABILIZE, ALT_HOLD, POSHOLD deflected),
  limited on a circle as ArduCopter's rc_input_to_roll_pitch is;
- yaw stick -> yaw rate up to YAW_RATE_MAX, clockwise positive;
- throttle -> collective thrust (STABILIZE, PX4 MANUAL): mid stick is hover, as ArduCopter's
  MOT_THST_HOVER and PX4's MPC_THR_HOVER place it;
- throttle -> climb rate (ALT_HOLD, LOITER, POSHOLD, ALTCTL, POSCTL): none within THR_DZ of mid,
  then linear to SPD_MAX_UP / SPD_MAX_DN at the ends;
- roll / pitch sticks -> a horizontal velocity in the heading's frame up to MAN_SPD_XY (LOITER,
  POSCTL), forward with the pitch stick pushed (nose down).
"""

from __future__ import annotations

import math

from trisar_fleet.vehicle.control import clip, limit_norm2
from trisar_fleet.vehicle.rc import Sticks

MID_THROTTLE = 0.5
THROTTLE_RANGE_PWM = 1000.0  # THR_DZ is in PWM microseconds of a 1000-wide throttle


def lean_angles(sticks: Sticks, angle_max_rad: float) -> tuple[float, float]:
    """Return (roll, pitch) NED Euler angles, radians; total lean at most angle_max_rad."""
    return limit_norm2(sticks.roll * angle_max_rad, sticks.pitch * angle_max_rad, angle_max_rad)


def yaw_rate(sticks: Sticks, yaw_rate_max_rad_s: float) -> float:
    """Return the body yaw rate, rad/s, clockwise (NED) positive."""
    return sticks.yaw * yaw_rate_max_rad_s


def thrust_fraction(throttle: float, hover_fraction: float) -> float:
    """Return collective thrust as a fraction of the maximum: 0, hover at mid stick, 1.

    Piecewise linear through (0, 0), (0.5, hover) and (1, 1).
    """
    t = clip(throttle, 0.0, 1.0)
    if t <= MID_THROTTLE:
        return hover_fraction * t / MID_THROTTLE
    return hover_fraction + (1.0 - hover_fraction) * (t - MID_THROTTLE) / (1.0 - MID_THROTTLE)


def climb_rate(throttle: float, deadzone_pwm: float, up_m_s: float, down_m_s: float) -> float:
    """Return the climb rate (m/s, up positive) the throttle asks for; 0 near mid stick."""
    dz = clip(deadzone_pwm / THROTTLE_RANGE_PWM, 0.0, 0.49)
    t = clip(throttle, 0.0, 1.0)
    top, bottom = MID_THROTTLE + dz, MID_THROTTLE - dz
    if t > top:
        return up_m_s * (t - top) / (1.0 - top)
    if t < bottom:
        return -down_m_s * (bottom - t) / bottom
    return 0.0


def body_velocity_enu(sticks: Sticks, yaw_ned_rad: float, speed_m_s: float) -> tuple[float, float]:
    """Return (east, north) m/s: pitch pushed flies forward, roll right flies right."""
    fwd, right = limit_norm2(-sticks.pitch * speed_m_s, sticks.roll * speed_m_s, speed_m_s)
    c, s = math.cos(yaw_ned_rad), math.sin(yaw_ned_rad)
    return fwd * s + right * c, fwd * c - right * s


def tilted_thrust_n(vertical_n: float, roll_rad: float, pitch_rad: float, cap_n: float) -> float:
    """Return the thrust that still lifts vertical_n at this lean (ArduCopter's angle boost)."""
    tilt_cos = max(math.cos(roll_rad) * math.cos(pitch_rad), 0.5)
    return clip(vertical_n / tilt_cos, 0.0, cap_n)
