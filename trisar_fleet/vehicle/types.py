"""Values that cross the vehicle's boundary: its state, a velocity setpoint, a command's outcome."""

from __future__ import annotations

from dataclasses import dataclass

from trisar_fleet.contract.personality import FlightMode

Vec3 = tuple[float, float, float]


@dataclass(frozen=True, slots=True)
class VelocitySetpoint:
    """A guided-mode velocity command in local ENU; yaw (ENU, rad) or yaw rate optional."""

    vel_enu_m_s: Vec3
    yaw_enu_rad: float | None = None
    yaw_rate_rad_s: float | None = None


@dataclass(frozen=True, slots=True)
class VehicleState:
    """Everything the vehicle knows of itself at one sim time (local ENU, SI units)."""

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
