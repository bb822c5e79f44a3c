"""Values that cross the vehicle's boundary: its state, a velocity setpoint, a command's outcome."""

from __future__ import annotations

import enum
import math
from dataclasses import dataclass
from typing import NamedTuple

from trisar_fleet.contract.frames import Vec3
from trisar_fleet.contract.personality import FlightMode


@dataclass(frozen=True, slots=True)
class VelocitySetpoint:
    """A guided-mode velocity command in local ENU; yaw (ENU, rad) or yaw rate optional."""

    vel_enu_m_s: Vec3
    yaw_enu_rad: float | None = None
    yaw_rate_rad_s: float | None = None


@dataclass(frozen=True, slots=True)
class PositionTarget:
    """A guided target beyond plain velocity: a position, with velocity / acceleration feed-forward.

    Local ENU. With a position the vehicle flies the shaped approach to it and holds it (no
    setpoint timeout, as ArduCopter); without one it flies the velocity (and, without velocity,
    the acceleration integrated) under the guided timeout. Yaw (ENU) or yaw rate optional.
    """

    pos_enu_m: Vec3 | None = None
    vel_enu_m_s: Vec3 | None = None
    accel_enu_m_s2: Vec3 | None = None
    yaw_enu_rad: float | None = None
    yaw_rate_rad_s: float | None = None


GuidedSetpoint = VelocitySetpoint | PositionTarget


class VehicleState(NamedTuple):
    """Everything the vehicle knows of itself at one sim time (local ENU, SI units).

    A NamedTuple, not a frozen dataclass: one is built every control period, and a frozen
    dataclass sets each of its twelve fields through object.__setattr__. Built every period with
    tuple.__new__(VehicleState, fields), in field order: a NamedTuple's own __new__ is a Python
    function that only forwards its arguments there (as FdmSample and AttitudeCommand).
    """

    sim_time_s: float
    pos_enu_m: Vec3
    vel_enu_m_s: Vec3
    accel_enu_m_s2: Vec3
    attitude_rpy_rad: Vec3  # roll, pitch, yaw of the body in NED (aviation convention)
    body_rates_rad_s: Vec3
    battery_pct: float
    mode: FlightMode
    armed: bool
    landed: bool
    ready_to_arm: bool
    home_enu_m: Vec3


class NavStatus(NamedTuple):
    """Where the vehicle is navigating and how far the mission is (NAV_CONTROLLER_OUTPUT,
    MISSION_CURRENT, POSITION_TARGET_*); positions local ENU.

    mission_state is MAVLink's MISSION_STATE number (1 no mission ... 5 complete). A NamedTuple:
    the endpoint asks for one every pass.
    """

    target_enu_m: Vec3 | None
    leg_from_enu_m: Vec3 | None
    mission_seq: int
    mission_total: int
    mission_state: int


@dataclass(frozen=True, slots=True)
class Accepted:
    """The vehicle did what was asked (or already was so: commands are idempotent)."""


@dataclass(frozen=True, slots=True)
class Refused:
    """The vehicle would not; `reason` is for a person ("PreArm: battery low").

    `temporary` means the same command may succeed later (MAV_RESULT_TEMPORARILY_REJECTED),
    otherwise it is denied in this state (MAV_RESULT_DENIED).
    """

    reason: str
    temporary: bool = False


CommandOutcome = Accepted | Refused


class Severity(enum.IntEnum):
    """How loud a vehicle event is; the numbers are MAVLink's MAV_SEVERITY (STATUSTEXT)."""

    EMERGENCY = 0
    ALERT = 1
    CRITICAL = 2
    ERROR = 3
    WARNING = 4
    NOTICE = 5
    INFO = 6
    DEBUG = 7


class VehicleEvent(NamedTuple):
    """Something a person should read (mode change, failsafe, refusal), stamped in sim time."""

    sim_time_s: float
    severity: Severity
    text: str


@dataclass(frozen=True, slots=True)
class Geofence:
    """An inclusion box in local ENU metres; max_enu_m[2] is the ceiling (above local z = 0)."""

    min_enu_m: Vec3
    max_enu_m: Vec3

    def __post_init__(self) -> None:
        for lo, hi, axis in zip(self.min_enu_m, self.max_enu_m, "xyz", strict=True):
            if not (math.isfinite(lo) and math.isfinite(hi) and lo < hi):
                raise ValueError(f"geofence {axis}: [{lo}, {hi}] is not a finite, non-empty range")

    def contains(self, pos_enu_m: Vec3) -> bool:
        """Return True when the position is inside the box (the floor is not enforced)."""
        x, y, z = pos_enu_m
        return (
            self.min_enu_m[0] <= x <= self.max_enu_m[0]
            and self.min_enu_m[1] <= y <= self.max_enu_m[1]
            and z <= self.max_enu_m[2]
        )


class FdmSample(NamedTuple):
    """The FDM's truth at one instant: local ENU, SI units, attitude NED (aviation).

    A NamedTuple, not a frozen dataclass: one is built every control period, at a third of the
    cost.
    """

    sim_time_s: float
    pos_enu_m: Vec3
    vel_enu_m_s: Vec3
    attitude_rpy_rad: Vec3
    body_rates_rad_s: Vec3
    height_agl_m: float
