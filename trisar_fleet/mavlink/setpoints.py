"""SET_POSITION_TARGET_* setpoints to the vehicle's VelocitySetpoint or PositionTarget (ENU).

Pure: takes the message's fields, returns a setpoint or a typed reason it is not one we fly.
type_mask bits mean *ignore* (MAVLink POSITION_TARGET_TYPEMASK), each of position, velocity and
acceleration all three or none, as ArduCopter documents: velocity only (3527) is
`decode_velocity`, the velocity path the study flies; position only (3576), position + velocity
(3520), with acceleration (3072), velocity + acceleration and acceleration only (3135) are
`decode_target`. LOCAL_NED positions are about the origin, LOCAL_OFFSET_NED about the vehicle;
BODY_NED and BODY_OFFSET_NED are forward, right, down about the vehicle, rotated by its heading
(vectors too); GLOBAL_INT altitudes are AMSL, GLOBAL_RELATIVE_ALT_INT above home, terrain frames
are refused for positions. All conversions go through contract.frames (mavlink.geo).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import NamedTuple

from trisar_fleet.contract.frames import (
    GeodeticOrigin,
    Vec3,
    body_to_ned,
    ned_to_enu,
    yaw_ned_to_enu,
)
from trisar_fleet.mavlink.geo import (
    GLOBAL_FRAMES,
    LAT_E7_MAX,
    LON_E7_MAX,
    BadCoordinate,
    global_to_enu,
)
from trisar_fleet.vehicle.types import PositionTarget, VelocitySetpoint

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


class DecodedSetpoint(NamedTuple):
    """A velocity setpoint and the NED velocity and yaw it was (for POSITION_TARGET echoes).

    This and the two below are NamedTuples: one of each per setpoint message, a third of a
    frozen dataclass's cost to build.
    """

    setpoint: VelocitySetpoint | PositionTarget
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
    if not _plausible(vel):
        return NotFlown(f"velocity {vel} is not finite or not plausible", invalid=True)
    if frame in BODY_FRAMES:
        vel_ned = body_to_ned(vel, heading_ned_rad)
    elif frame in NED_FRAMES:
        vel_ned = vel
    else:
        return NotFlown(f"coordinate frame {frame} is not supported", invalid=False)
    yaw_enu = None
    yaw_ned = math.nan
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
    setpoint = VelocitySetpoint(ned_to_enu(vel_ned), yaw_enu, yaw_rate_enu)  # velocity, yaw, rate
    return tuple.__new__(DecodedSetpoint, (setpoint, vel_ned, yaw_ned))  # see VehicleState


def _plausible(v: Vec3) -> bool:
    """Return whether each component is finite and within MAX_SPEED_M_S (NaN compares false)."""
    x, y, z = v
    limit = MAX_SPEED_M_S
    return -limit <= x <= limit and -limit <= y <= limit and -limit <= z <= limit


LOCAL_POSITION_FRAMES = frozenset(
    {FRAME_LOCAL_NED, FRAME_LOCAL_OFFSET_NED, FRAME_BODY_NED, FRAME_BODY_OFFSET_NED}
)


class SetpointMessage(NamedTuple):
    """The fields of SET_POSITION_TARGET_LOCAL_NED or _GLOBAL_INT (x, y: lat_int, lon_int)."""

    frame: int
    type_mask: int
    position: Vec3
    vel: Vec3
    accel: Vec3
    yaw_rad: float
    yaw_rate_rad_s: float
    is_global: bool


class VehicleFrame(NamedTuple):
    """What relative frames are relative to: the vehicle's position and heading, home, origin."""

    pos_enu_m: Vec3
    heading_ned_rad: float
    home_enu_m: Vec3
    origin: GeodeticOrigin


_VECTOR_BITS = MASK_POSITION | MASK_VELOCITY | MASK_ACCEL
_VELOCITY_ONLY = MASK_POSITION | MASK_ACCEL  # position and acceleration ignored, velocity used


def _used(type_mask: int, bits: int) -> bool | None:
    """Return True (all used), False (all ignored) or None (some: not a documented mask)."""
    ignored = type_mask & bits
    return True if ignored == 0 else False if ignored == bits else None


def decode_target(msg: SetpointMessage, here: VehicleFrame) -> DecodedSetpoint | NotFlown:
    """Return what a SET_POSITION_TARGET_* message commands (module doc), or why not."""
    if msg.type_mask & _VECTOR_BITS == _VELOCITY_ONLY:  # what _used would find, sooner
        return decode_velocity(
            msg.frame,
            msg.type_mask,
            msg.vel,
            msg.yaw_rad,
            msg.yaw_rate_rad_s,
            here.heading_ned_rad,
        )
    pos_used = _used(msg.type_mask, MASK_POSITION)
    vel_used = _used(msg.type_mask, MASK_VELOCITY)
    acc_used = _used(msg.type_mask, MASK_ACCEL)
    if pos_used is None or vel_used is None or acc_used is None:
        return NotFlown(f"type_mask {msg.type_mask} uses only part of a vector", invalid=False)
    if not (pos_used or vel_used or acc_used):
        return NotFlown(f"type_mask {msg.type_mask} ignores every target", invalid=False)
    if acc_used and msg.type_mask & MASK_FORCE:
        return NotFlown("force setpoints are not flown", invalid=False)
    body = msg.frame in BODY_FRAMES
    if not (body or msg.frame in NED_FRAMES):
        return NotFlown(f"coordinate frame {msg.frame} is not supported", invalid=False)
    vel_ned = _vector(msg.vel, body, here) if vel_used else None
    acc_ned = _vector(msg.accel, body, here) if acc_used else None
    for name, vec in (("velocity", vel_ned), ("acceleration", acc_ned)):
        if vec is not None and not _plausible(vec):
            return NotFlown(f"{name} {vec} is not finite or not plausible", invalid=True)
    pos_enu: Vec3 | None = None
    if pos_used:
        pos = _position(msg, body, here)
        if isinstance(pos, NotFlown):
            return pos
        pos_enu = pos
    yaw = _yaw(msg, body, here.heading_ned_rad)
    if isinstance(yaw, NotFlown):
        return yaw
    yaw_ned, yaw_enu, yaw_rate_enu = yaw
    target = PositionTarget(
        pos_enu_m=pos_enu,
        vel_enu_m_s=None if vel_ned is None else ned_to_enu(vel_ned),
        accel_enu_m_s2=None if acc_ned is None else ned_to_enu(acc_ned),
        yaw_enu_rad=yaw_enu,
        yaw_rate_rad_s=yaw_rate_enu,
    )
    return DecodedSetpoint(target, vel_ned or (0.0, 0.0, 0.0), yaw_ned)


def _vector(v: Vec3, body: bool, here: VehicleFrame) -> Vec3:
    return body_to_ned(v, here.heading_ned_rad) if body else v


def _position(msg: SetpointMessage, body: bool, here: VehicleFrame) -> Vec3 | NotFlown:
    """Return the target position in local ENU, or why it is not one."""
    if msg.is_global:
        if msg.frame not in GLOBAL_FRAMES:
            return NotFlown(f"frame {msg.frame} has no position this vehicle flies", False)
        lat, lon, alt = msg.position
        if abs(lat) > LAT_E7_MAX or abs(lon) > LON_E7_MAX:
            return NotFlown(f"position {msg.position} is not on the globe", invalid=True)
        pos = global_to_enu(
            msg.frame, round(lat), round(lon), alt, origin=here.origin, home_enu_m=here.home_enu_m
        )
        if isinstance(pos, BadCoordinate):
            return NotFlown(f"position {msg.position} is not usable", invalid=True)
        return pos
    if msg.frame not in LOCAL_POSITION_FRAMES:
        return NotFlown(f"frame {msg.frame} is not a local frame", invalid=False)
    if not all(math.isfinite(c) and abs(c) < 1e6 for c in msg.position):
        return NotFlown(f"position {msg.position} is not finite or not plausible", invalid=True)
    offset_enu = ned_to_enu(_vector(msg.position, body, here))
    if msg.frame == FRAME_LOCAL_NED:
        return offset_enu
    x, y, z = here.pos_enu_m
    return x + offset_enu[0], y + offset_enu[1], z + offset_enu[2]


def _yaw(
    msg: SetpointMessage, body: bool, heading_ned_rad: float
) -> tuple[float, float | None, float | None] | NotFlown:
    """Return (yaw NED or NaN, yaw ENU or None, yaw rate ENU or None) of the message."""
    yaw_ned, yaw_enu, rate_enu = math.nan, None, None
    if not msg.type_mask & MASK_YAW:
        if not math.isfinite(msg.yaw_rad):
            return NotFlown(f"yaw {msg.yaw_rad} is not finite", invalid=True)
        yaw_ned = heading_ned_rad + msg.yaw_rad if body else msg.yaw_rad
        yaw_enu = yaw_ned_to_enu(yaw_ned)
    if not msg.type_mask & MASK_YAW_RATE:
        if not math.isfinite(msg.yaw_rate_rad_s):
            return NotFlown(f"yaw rate {msg.yaw_rate_rad_s} is not finite", invalid=True)
        rate_enu = -msg.yaw_rate_rad_s
    return yaw_ned, yaw_enu, rate_enu
