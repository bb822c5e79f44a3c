"""Controller maths of the outer loops: velocity -> acceleration -> attitude and thrust.

Pure: plain floats (3-vectors as tuples; numpy is slower at this size), no clock, no adapter.
Frames: positions, velocities and accelerations in local ENU; the attitude it returns is the
NED Euler roll and pitch (aviation convention) the JSBSim flight-control system tracks.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import NamedTuple

from trisar_fleet.vehicle.types import Vec3

GRAVITY_M_S2 = 9.80665


class AttitudeCommand(NamedTuple):
    """What the inner loops get: NED Euler roll/pitch, body yaw rate, collective thrust.

    A NamedTuple (one per control period): a third of a frozen dataclass's cost.
    """

    roll_rad: float
    pitch_rad: float
    yaw_rate_rad_s: float
    thrust_n: float


@dataclass(frozen=True, slots=True)
class Gains:
    """Outer-loop gains and limits, read from the parameter table once per change."""

    vel_xy_p: float
    vel_xy_i: float
    vel_z_p: float
    vel_z_i: float
    acc_max_xy: float
    acc_max_z: float
    tilt_max_rad: float
    yaw_p: float
    yaw_rate_max_rad_s: float


def clip(value: float, lo: float, hi: float) -> float:
    """Return value limited to [lo, hi] (as min(max(value, lo), hi) picks it, NaN included).

    The control period's limits are compared inline or here, not with the builtins: on Python
    3.11 a two-argument min() or max() costs about ten comparisons (argument parsing, iteration).
    """
    return lo if value < lo else hi if value > hi else value


def limit_norm2(x: float, y: float, limit: float) -> tuple[float, float]:
    """Scale the 2-vector (x, y) down so its length is at most limit."""
    n = math.hypot(x, y)
    if n <= limit or n == 0.0:
        return x, y
    k = limit / n
    return x * k, y * k


def accel_to_attitude(
    acc_enu_m_s2: Vec3, yaw_ned_rad: float, mass_kg: float, tilt_max_rad: float, thrust_max_n: float
) -> tuple[float, float, float]:
    """Return (roll, pitch, thrust_n) that make the body accelerate at acc_enu_m_s2.

    The vertical demand has priority: the horizontal part is shortened so the tilt stays within
    tilt_max_rad, and the thrust within [0, thrust_max_n].
    """
    ae, an, au = acc_enu_m_s2
    lift = GRAVITY_M_S2 + au
    floor = 0.1 * GRAVITY_M_S2
    lift = floor if floor > lift else lift  # max(lift, floor) (see clip)
    ae, an = limit_norm2(ae, an, lift * math.tan(tilt_max_rad))
    c, s = math.cos(yaw_ned_rad), math.sin(yaw_ned_rad)
    a_fwd = an * c + ae * s
    a_right = -an * s + ae * c
    pitch = math.atan2(-a_fwd, lift)
    roll = math.atan2(a_right * math.cos(pitch), lift)
    thrust = mass_kg * math.sqrt(a_fwd * a_fwd + a_right * a_right + lift * lift)
    return roll, pitch, thrust_max_n if thrust_max_n < thrust else thrust  # min (see clip)


class VelocityController:
    """PI control of ENU velocity to an ENU acceleration, with limits and anti-windup."""

    def __init__(self) -> None:
        self.i_xy = [0.0, 0.0]
        self.i_z = 0.0

    def reset(self) -> None:
        """Forget the integrators (on arming, reset and touchdown)."""
        self.i_xy = [0.0, 0.0]
        self.i_z = 0.0

    def update(self, dt_s: float, vel_sp: Vec3, vel: Vec3, g: Gains) -> Vec3:
        """Return the acceleration (ENU m/s2) that drives vel towards vel_sp."""
        ex, ey, ez = vel_sp[0] - vel[0], vel_sp[1] - vel[1], vel_sp[2] - vel[2]
        i_lim_xy, i_lim_z = g.acc_max_xy, g.acc_max_z
        rx, ry = g.vel_xy_p * ex + self.i_xy[0], g.vel_xy_p * ey + self.i_xy[1]
        if math.hypot(rx, ry) < g.acc_max_xy:  # conditional integration: no windup at the limit
            self.i_xy[0] = clip(self.i_xy[0] + g.vel_xy_i * ex * dt_s, -i_lim_xy, i_lim_xy)
            self.i_xy[1] = clip(self.i_xy[1] + g.vel_xy_i * ey * dt_s, -i_lim_xy, i_lim_xy)
        rz = g.vel_z_p * ez + self.i_z
        if abs(rz) < g.acc_max_z:
            self.i_z = clip(self.i_z + g.vel_z_i * ez * dt_s, -i_lim_z, i_lim_z)
        ax, ay = limit_norm2(rx, ry, g.acc_max_xy)
        az = clip(rz, -g.acc_max_z, g.acc_max_z)
        return ax, ay, az


def sqrt_speed(distance_m: float, speed_max_m_s: float, accel_m_s2: float, p_gain: float) -> float:
    """Return the approach speed towards a point distance_m away (ArduPilot's sqrt controller).

    Linear (p_gain * d) near the point, sqrt(2 a d) braking curve further out, capped at
    speed_max_m_s: the vehicle arrives without overshoot at a bounded deceleration.
    """
    if p_gain <= 0.0:
        return 0.0
    d_lin = accel_m_s2 / (p_gain * p_gain)
    if distance_m <= d_lin:
        v = p_gain * distance_m
    else:
        v = math.sqrt(2.0 * accel_m_s2 * (distance_m - 0.5 * d_lin))
    return speed_max_m_s if speed_max_m_s < v else v  # min (see clip)


def yaw_rate_to_hold(yaw_sp_ned_rad: float, yaw_ned_rad: float, g: Gains) -> float:
    """Return the yaw rate (rad/s, NED) that turns the heading towards yaw_sp_ned_rad."""
    err = (yaw_sp_ned_rad - yaw_ned_rad + math.pi) % (2.0 * math.pi) - math.pi
    return clip(g.yaw_p * err, -g.yaw_rate_max_rad_s, g.yaw_rate_max_rad_s)
