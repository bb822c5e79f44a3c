"""Position control: a target position becomes the velocity command the velocity loop flies.

Pure (plain floats, local ENU, sim time only). The approach is shaped as ArduCopter's WPNav and
PX4's auto position control shape it: horizontal speed from the sqrt braking curve
(`control.sqrt_speed`) capped at the cruise speed, climb and descent likewise capped at their own
speeds, and the commanded velocity slewed at the approach acceleration, so a far goto starts
smoothly and arrives without overshoot. Along a leg (AUTO) the speed runs along the track and a
P term pulls the vehicle back onto it. Velocity feed-forward is added to the shaped command;
the command's own rate of change (`accel_ff_enu_m_s2`) and a target's acceleration feed-forward
go to the velocity loop's output (see `Autopilot`), so the loop does not lag the shaped curve.
"""

from __future__ import annotations

import math
from typing import NamedTuple

from trisar_fleet.vehicle.control import clip, limit_norm2, sqrt_speed
from trisar_fleet.vehicle.types import Vec3

TRACK_MIN_LEG_M = 1.0
"""Legs shorter than this are flown straight at the target, without track keeping."""


class ApproachLimits(NamedTuple):
    """Speeds (m/s), acceleration (m/s2) and P gains (1/s) of the shaped approach.

    A NamedTuple (one per control period of a position target): cheaper than a dataclass.
    """

    speed_xy_m_s: float
    speed_up_m_s: float
    speed_dn_m_s: float
    accel_m_s2: float
    pos_xy_p: float
    pos_z_p: float


class PositionController:
    """Shaped approach to a position; keeps the last command to slew from (reset on re-entry)."""

    def __init__(self) -> None:
        self._last_cmd: Vec3 | None = None
        self.accel_ff_enu_m_s2: Vec3 = (0.0, 0.0, 0.0)

    def reset(self, vel_enu_m_s: Vec3 | None = None) -> None:
        """Start the slew from vel_enu_m_s (the vehicle's velocity), or afresh when None."""
        self._last_cmd = vel_enu_m_s
        self.accel_ff_enu_m_s2 = (0.0, 0.0, 0.0)

    def velocity(
        self,
        dt_s: float,
        pos_enu_m: Vec3,
        target_enu_m: Vec3,
        limits: ApproachLimits,
        *,
        vel_ff_enu_m_s: Vec3 = (0.0, 0.0, 0.0),
        track_from_enu_m: Vec3 | None = None,
    ) -> Vec3:
        """Return the ENU velocity command towards target_enu_m this control period."""
        vx, vy = horizontal_approach(pos_enu_m, target_enu_m, limits, track_from_enu_m)
        vz = vertical_approach(pos_enu_m[2], target_enu_m[2], limits)
        vx, vy = limit_norm2(vx + vel_ff_enu_m_s[0], vy + vel_ff_enu_m_s[1], limits.speed_xy_m_s)
        vz = clip(vz + vel_ff_enu_m_s[2], -limits.speed_dn_m_s, limits.speed_up_m_s)
        cmd = self._slew((vx, vy, vz), limits.accel_m_s2 * dt_s)
        last = self._last_cmd
        if last is not None and dt_s > 0.0:  # the shaped command's own acceleration
            self.accel_ff_enu_m_s2 = (
                (cmd[0] - last[0]) / dt_s,
                (cmd[1] - last[1]) / dt_s,
                (cmd[2] - last[2]) / dt_s,
            )
        self._last_cmd = cmd
        return cmd

    def _slew(self, cmd: Vec3, dv_max: float) -> Vec3:
        """Limit the change of the command to dv_max per period (horizontal and vertical)."""
        last = self._last_cmd
        if last is None:
            return cmd
        dx, dy = limit_norm2(cmd[0] - last[0], cmd[1] - last[1], dv_max)
        dz = clip(cmd[2] - last[2], -dv_max, dv_max)
        return last[0] + dx, last[1] + dy, last[2] + dz


def horizontal_approach(
    pos_enu_m: Vec3, target_enu_m: Vec3, limits: ApproachLimits, track_from_enu_m: Vec3 | None
) -> tuple[float, float]:
    """Return the horizontal velocity (ENU) of the approach, keeping to the leg when given one."""
    dx, dy = target_enu_m[0] - pos_enu_m[0], target_enu_m[1] - pos_enu_m[1]
    dist = math.hypot(dx, dy)
    if dist < 1e-6:
        return 0.0, 0.0
    accel, p = limits.accel_m_s2, limits.pos_xy_p
    if track_from_enu_m is not None:
        lx, ly = target_enu_m[0] - track_from_enu_m[0], target_enu_m[1] - track_from_enu_m[1]
        leg = math.hypot(lx, ly)
        if leg >= TRACK_MIN_LEG_M:
            ux, uy = lx / leg, ly / leg
            along = dx * ux + dy * uy  # distance still to go along the leg
            if along > TRACK_MIN_LEG_M:
                speed = sqrt_speed(along, limits.speed_xy_m_s, accel, p)
                cross_x, cross_y = dx - along * ux, dy - along * uy  # back onto the line
                return speed * ux + p * cross_x, speed * uy + p * cross_y
    speed = sqrt_speed(dist, limits.speed_xy_m_s, accel, p)
    return dx / dist * speed, dy / dist * speed


def vertical_approach(z_m: float, target_z_m: float, limits: ApproachLimits) -> float:
    """Return the climb rate (ENU, up positive) of the approach to target_z_m."""
    dz = target_z_m - z_m
    cap = limits.speed_up_m_s if dz > 0.0 else limits.speed_dn_m_s
    return math.copysign(sqrt_speed(abs(dz), cap, limits.accel_m_s2, limits.pos_z_p), dz)


def distance_m(a_enu_m: Vec3, b_enu_m: Vec3) -> float:
    """Return the 3-D distance between two ENU points."""
    return math.dist(a_enu_m, b_enu_m)


def cross_track_m(pos_enu_m: Vec3, leg_from_enu_m: Vec3, leg_to_enu_m: Vec3) -> float:
    """Return the horizontal distance of pos from the line through a leg (0 for a short leg)."""
    lx, ly = leg_to_enu_m[0] - leg_from_enu_m[0], leg_to_enu_m[1] - leg_from_enu_m[1]
    leg = math.hypot(lx, ly)
    if leg < 1e-6:
        return 0.0
    px, py = pos_enu_m[0] - leg_from_enu_m[0], pos_enu_m[1] - leg_from_enu_m[1]
    return abs(px * ly - py * lx) / leg
