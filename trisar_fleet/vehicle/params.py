"""The vehicle's parameter table: autopilot gains, limits and failsafe settings, one home each.

Every parameter has a name of at most 16 characters (MAVLink PARAM_VALUE.param_id), a type, a
default, an allowed range, a unit and a one-line doc; the same table serves PARAM_* on the wire,
the CLI and the docs. Failsafe action parameters take a `FailsafeAction` number:
0 none (report only), 1 RTL, 2 land, 3 hold. Pure: imports no adapter library.
"""

from __future__ import annotations

import enum
import math
from collections.abc import Iterator
from dataclasses import dataclass

from trisar_fleet.vehicle.errors import ParamError
from trisar_fleet.vehicle.rc_params import RC_PARAM_ROWS

PARAM_ID_MAX_CHARS = 16


class FailsafeAction(enum.IntEnum):
    """What a failsafe does when it fires; the number is the parameter's value."""

    NONE = 0
    RTL = 1
    LAND = 2
    HOLD = 3


@dataclass(frozen=True, slots=True)
class ParamSpec:
    """One parameter's definition; `kind` is int or float (MAVLink carries both as REAL32)."""

    name: str
    kind: type
    default: float
    min_value: float
    max_value: float
    unit: str
    doc: str

    def __post_init__(self) -> None:
        if not 0 < len(self.name) <= PARAM_ID_MAX_CHARS:
            raise ValueError(f"param name {self.name!r} must be 1..{PARAM_ID_MAX_CHARS} chars")
        if not self.min_value <= self.default <= self.max_value:
            raise ValueError(f"param {self.name}: default {self.default} outside range")


_A = "0 none, 1 RTL, 2 land, 3 hold"
PARAM_SPECS: tuple[ParamSpec, ...] = (
    # Arming and landing.
    ParamSpec(
        "ARM_SETTLE_S", float, 2.0, 0.0, 60.0, "s", "not ready to arm this long after boot or reset"
    ),
    ParamSpec("ARM_MAX_TILT", float, 15.0, 1.0, 90.0, "deg", "arming refused when tilted more"),
    ParamSpec(
        "DISARM_DELAY",
        float,
        10.0,
        0.0,
        300.0,
        "s",
        "auto-disarm when armed idle on the ground; 0 off",
    ),
    ParamSpec(
        "LAND_DISARM_S", float, 1.0, 0.0, 30.0, "s", "disarm this long after touchdown in LAND/RTL"
    ),
    ParamSpec("LAND_SPEED", float, 0.5, 0.1, 3.0, "m/s", "final descent speed below LAND_ALT_LOW"),
    ParamSpec("LAND_SPEED_HI", float, 2.0, 0.1, 5.0, "m/s", "descent speed above LAND_ALT_LOW"),
    ParamSpec(
        "LAND_ALT_LOW", float, 5.0, 0.5, 50.0, "m", "height above ground where LAND slows down"
    ),
    # Takeoff and RTL.
    ParamSpec("TKOFF_ALT", float, 10.0, 0.5, 500.0, "m", "default takeoff altitude above home"),
    ParamSpec("TKOFF_SPEED", float, 2.5, 0.2, 5.0, "m/s", "takeoff climb rate"),
    ParamSpec(
        "RTL_ALT", float, 15.0, 0.0, 500.0, "m", "climb to at least this above home before RTL"
    ),
    ParamSpec("RTL_SPEED", float, 8.0, 0.5, 20.0, "m/s", "horizontal speed of the return to home"),
    # Limits.
    ParamSpec("ANGLE_MAX", float, 35.0, 5.0, 60.0, "deg", "maximum tilt the autopilot commands"),
    ParamSpec(
        "SPD_MAX_XY", float, 16.0, 1.0, 30.0, "m/s", "horizontal setpoints are clipped to this"
    ),
    ParamSpec("SPD_MAX_UP", float, 5.0, 0.5, 10.0, "m/s", "climb setpoints are clipped to this"),
    ParamSpec("SPD_MAX_DN", float, 3.0, 0.5, 10.0, "m/s", "descent setpoints are clipped to this"),
    ParamSpec(
        "SP_ABSURD", float, 100.0, 10.0, 1000.0, "m/s", "setpoints faster than this are refused"
    ),
    ParamSpec("ACC_MAX_XY", float, 5.0, 0.5, 15.0, "m/s2", "horizontal acceleration limit"),
    ParamSpec("ACC_MAX_Z", float, 4.0, 0.5, 15.0, "m/s2", "vertical acceleration limit"),
    ParamSpec("YAW_RATE_MAX", float, 90.0, 5.0, 360.0, "deg/s", "yaw-rate limit"),
    # Position control: goto, position targets, AUTO (ArduCopter WPNAV_*, PX4 MPC_*/NAV_ACC_RAD).
    ParamSpec("WP_SPEED", float, 10.0, 0.5, 30.0, "m/s", "horizontal speed towards a position"),
    ParamSpec("WP_SPEED_UP", float, 2.5, 0.1, 10.0, "m/s", "climb speed towards a position"),
    ParamSpec("WP_SPEED_DN", float, 1.5, 0.1, 10.0, "m/s", "descent speed towards a position"),
    ParamSpec("WP_ACCEL", float, 2.5, 0.2, 15.0, "m/s2", "acceleration of the shaped approach"),
    ParamSpec("WP_RADIUS", float, 2.0, 0.1, 100.0, "m", "waypoint reached within this distance"),
    ParamSpec("RALLY_INCL_HOME", int, 1, 0, 1, "bool", "RTL may pick home over rally points"),
    # Outer-loop gains (Python, at the control rate).
    ParamSpec("POS_XY_P", float, 1.0, 0.0, 10.0, "1/s", "horizontal position error to velocity"),
    ParamSpec(
        "VEL_XY_P", float, 2.5, 0.0, 20.0, "1/s", "horizontal velocity error to acceleration"
    ),
    ParamSpec("VEL_XY_I", float, 1.5, 0.0, 20.0, "1/s2", "horizontal velocity integral gain"),
    ParamSpec("POS_Z_P", float, 1.5, 0.0, 10.0, "1/s", "altitude error to climb rate"),
    ParamSpec("VEL_Z_P", float, 4.0, 0.0, 20.0, "1/s", "climb-rate error to acceleration"),
    ParamSpec("VEL_Z_I", float, 2.0, 0.0, 20.0, "1/s2", "climb-rate integral gain"),
    ParamSpec("YAW_P", float, 2.0, 0.0, 20.0, "1/s", "heading error to yaw rate"),
    # Inner-loop gains (JSBSim flight-control system, at the physics rate).
    ParamSpec("ATT_P", float, 7.0, 0.5, 30.0, "1/s", "attitude error to body rate (JSBSim FCS)"),
    ParamSpec(
        "RATE_RP_P", float, 0.30, 0.01, 3.0, "N*m*s", "roll/pitch rate error to moment (FCS)"
    ),
    ParamSpec("RATE_Y_P", float, 0.12, 0.01, 3.0, "N*m*s", "yaw rate error to moment (FCS)"),
    # Failsafes.
    ParamSpec(
        "GUID_TIMEOUT",
        float,
        3.0,
        0.0,
        120.0,
        "s",
        "GUIDED with no setpoint this long: brake, hold; 0 off",
    ),
    ParamSpec("FS_GCS_ENABLE", int, 1, 0, 3, "enum", f"action on ground-station loss: {_A}"),
    ParamSpec(
        "FS_GCS_TIMEOUT", float, 5.0, 0.5, 120.0, "s", "no GCS heartbeat this long is a loss"
    ),
    ParamSpec("BATT_ARM_PCT", float, 25.0, 0.0, 100.0, "%", "arming refused below this charge"),
    ParamSpec("BATT_LOW_PCT", float, 20.0, 0.0, 100.0, "%", "low-battery failsafe threshold"),
    ParamSpec("BATT_CRT_PCT", float, 10.0, 0.0, 100.0, "%", "critical-battery failsafe threshold"),
    ParamSpec("BATT_FS_LOW_ACT", int, 1, 0, 3, "enum", f"action on low battery: {_A}"),
    ParamSpec("BATT_FS_CRT_ACT", int, 2, 0, 3, "enum", f"action on critical battery: {_A}"),
    ParamSpec("FENCE_ENABLE", int, 1, 0, 1, "bool", "geofence (mission box, uploaded fences) on"),
    ParamSpec("FENCE_ACTION", int, 1, 0, 3, "enum", f"action on a geofence breach: {_A}"),
    # RC input and the stick-flown modes.
    *(ParamSpec(*row) for row in RC_PARAM_ROWS),
)


class ParamTable:
    """Named parameter values with range checks; `version` counts changes for cheap polling."""

    def __init__(self, specs: tuple[ParamSpec, ...] = PARAM_SPECS) -> None:
        self._specs = {s.name: s for s in specs}
        if len(self._specs) != len(specs):
            raise ValueError("duplicate parameter names")
        self.values: dict[str, float] = {s.name: s.kind(s.default) for s in specs}
        self.version = 0

    def spec(self, name: str) -> ParamSpec:
        """Return a parameter's definition; raise ParamError for an unknown name."""
        try:
            return self._specs[name]
        except KeyError:
            raise ParamError(name, "no such parameter") from None

    def get(self, name: str) -> float:
        """Return a parameter's current value."""
        self.spec(name)
        return self.values[name]

    def set(self, name: str, value: float) -> float:
        """Set a parameter after checking type and range; return the value stored.

        Raises:
            ParamError: unknown name, non-finite value, non-integral int, or outside the range.
        """
        spec = self.spec(name)
        value = float(value)
        if not math.isfinite(value):
            raise ParamError(name, f"value {value} is not finite")
        if spec.kind is int and value != round(value):
            raise ParamError(name, f"value {value} is not an integer")
        if not spec.min_value <= value <= spec.max_value:
            raise ParamError(name, f"value {value} is outside [{spec.min_value}, {spec.max_value}]")
        stored = spec.kind(round(value)) if spec.kind is int else value
        self.values[name] = stored
        self.version += 1
        return stored

    def list(self) -> tuple[ParamSpec, ...]:
        """Return every definition in table order (PARAM_REQUEST_LIST order)."""
        return tuple(self._specs.values())

    def __iter__(self) -> Iterator[str]:
        return iter(self._specs)

    def __len__(self) -> int:
        return len(self._specs)

    def __contains__(self, name: object) -> bool:
        return name in self._specs

    def action(self, name: str) -> FailsafeAction:
        """Return an action parameter's value as a FailsafeAction."""
        return FailsafeAction(int(self.get(name)))
