"""SET_POSITION_TARGET_* velocity setpoints to the vehicle's VelocitySetpoint (local ENU).

Pure: takes the message's fields, returns a setpoint or a typed reason it is not one we fly.
type_mask bits mean *ignore* (MAVLink POSITION_TARGET_TYPEMASK); the velocity bits must be clear,
positions and accelerations are not flown (the vehicle takes velocity only). LOCAL_NED and the
global frames carry NED velocity; BODY_NED (and ArduPilot's BODY_OFFSET_NED) is forward, right,
down, rotated by the vehicle's heading. All conversions go through contract.frames.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from trisar_fleet.contract.frames import Vec3, body_to_ned, ned_to_enu, yaw_ned_to_enu
from trisar_fleet.vehicle.types import VelocitySetpoint

MASK_POSITION = 0b111
MASK_VELOCITY = 0b111000
MASK_ACCEL = 0b111000000
MASK_FORCE = 1 << 9
MASK_YAW = 1 << 10
MASK_YAW_RATE = 1 << 11

FRAME_GLOBAL = 0
FRAME_LOCAL_NED = 1
FRAME_GLOBAL_RELATIVE_ALT = 3
FRAME_LOCAL_OFFSET_NED = 7
FRAME_BODY_NED = 8
FRAME_BODY_OFFSET_NED = 9
FRAME_GLOBAL_INT = 5
FRAME_GLOBAL_RELATIVE_ALT_INT = 6
FRAME_GLOBAL_TERRAIN_ALT_INT = 11
NED_FRAMES = frozenset(
    {
        FRAME_GLOBAL,
        FRAME_LOCAL_NED,
        FRAME_GLOBAL_RELATIVE_ALT,
        FRAME_LOCAL_OFFSET_NED,
        FRAME_GLOBAL_INT,
        FRAME_GLOBAL_RELATIVE_ALT_INT,
        FRAME_GLOBAL_TERRAIN_ALT_INT,
    }
)
BODY_FRAMES = frozenset({FRAME_BODY_NED, FRAME_BODY_OFFSET_NED})
MAX_SPEED_M_S = 100.0  # anything faster is a corrupt message, not a command


@dataclass(frozen=True, slots=True)
class NotFlown:
    """Why a setpoint message is not turned into a command; `invalid` marks bad values."""

    reason: str
    invalid: bool


@dataclass(frozen=True, slots=True)
class DecodedSetpoint:
    """A velocity setpoint and the NED velocity and yaw it was (for POSITION_TARGET echoes)."""

    setpoint: VelocitySetpoint
    vel_ned_m_s: Vec3
    yaw_ned_rad: float  # NaN when not commanded


def decode_velocity(  # noqa: PLR0917  (one positional per message field)
    frame: int,
    type_mask: int,
    vel: Vec3,
    yaw_rad: float,
    yaw_rate_rad_s: float,
    heading_ned_rad: float,
) -> DecodedSetpoint | NotFlown:
    """Return the velocity setpoint a SET_POSITION_TARGET_* message commands, or why not."""
    if type_mask & MASK_VELOCITY:
        if type_mask & MASK_POSITION != MASK_POSITION:
            return NotFlown("position setpoints are not flown, only velocity", invalid=False)
        return NotFlown(f"type_mask {type_mask} ignores velocity", invalid=False)
    if not all(math.isfinite(v) and abs(v) <= MAX_SPEED_M_S for v in vel):
        return NotFlown(f"velocity {vel} is not finite or not plausible", invalid=True)
    if frame in BODY_FRAMES:
        vel_ned = body_to_ned(vel, heading_ned_rad)
    elif frame in NED_FRAMES:
        vel_ned = vel
    else:
        return NotFlown(f"coordinate frame {frame} is not supported", invalid=False)
    yaw_enu = None
    yaw_ned = float("nan")
    if not type_mask & MASK_YAW:
        if not math.isfinite(yaw_rad):
            return NotFlown(f"yaw {yaw_rad} is not finite", invalid=True)
        yaw_ned = heading_ned_rad + yaw_rad if frame in BODY_FRAMES else yaw_rad
        yaw_enu = yaw_ned_to_enu(yaw_ned)
    yaw_rate_enu = None
    if not type_mask & MASK_YAW_RATE:
        if not math.isfinite(yaw_rate_rad_s):
            return NotFlown(f"yaw rate {yaw_rate_rad_s} is not finite", invalid=True)
        yaw_rate_enu = -yaw_rate_rad_s  # NED yaw is clockwise, ENU counter-clockwise
    setpoint = VelocitySetpoint(
        vel_enu_m_s=ned_to_enu(vel_ned), yaw_enu_rad=yaw_enu, yaw_rate_rad_s=yaw_rate_enu
    )
    return DecodedSetpoint(setpoint, vel_ned, yaw_ned)
