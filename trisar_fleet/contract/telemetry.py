"""The fleet telemetry schema: what every vehicle publishes on trisar/<fleet>/vehicle/<id>/state.

Versioned: a consumer that meets another TELEMETRY_SCHEMA_VERSION raises SchemaVersionError rather
than misreading fields. Positions and velocities are local ENU about the mission's origin; attitude
is the aviation convention (roll, pitch, yaw of the body in NED), as MAVLink ATTITUDE carries it.

The payload is one fixed 144-byte little-endian record (docs/architecture.md#the-state-record):
a drone encodes, and a ground station decodes, one per vehicle per lockstep tick, so at 200
vehicles the JSON of schema version 1 cost more than the control step.
"""

from __future__ import annotations

import functools
import math
import struct
from dataclasses import dataclass

from trisar_fleet.contract.errors import ContractError, SchemaVersionError
from trisar_fleet.contract.frames import Vec3

TELEMETRY_SCHEMA_VERSION = 2
_KIND = "vehicle_state"
_MAGIC = b"TV"
_ARMED, _LANDED = 0x01, 0x02
_MODE_BYTES = 16
# magic, version, flags, vehicle id, tick, sim time, pos, vel, acc, rpy, battery, mode
_RECORD = struct.Struct(f"<2sBBIqd3d3d3d3dd{_MODE_BYTES}s")
TELEMETRY_RECORD_BYTES = _RECORD.size
_VECTORS = (("pos", 1), ("vel", 4), ("acc", 7), ("rpy", 10))  # offsets in the float run


@dataclass(frozen=True, slots=True)
class VehicleTelemetry:
    """One vehicle's state at one sim time, as the fleet bus carries it.

    `tick` is the lockstep tick this state completes (-1 in realtime); `mode` is a FlightMode value.
    """

    vehicle_id: int
    sim_time_s: float
    pos_enu_m: Vec3
    vel_enu_m_s: Vec3
    accel_enu_m_s2: Vec3
    attitude_rpy_rad: Vec3
    battery_pct: float
    mode: str
    armed: bool
    landed: bool
    tick: int = -1

    def encode(self) -> bytes:
        """Return the wire payload; raise ContractError for a field the record cannot hold."""
        return encode_record(
            self.vehicle_id,
            self.sim_time_s,
            self.pos_enu_m,
            self.vel_enu_m_s,
            self.accel_enu_m_s2,
            self.attitude_rpy_rad,
            self.battery_pct,
            self.mode,
            self.armed,
            self.landed,
            self.tick,
        )

    @classmethod
    def decode(cls, payload: bytes) -> VehicleTelemetry:
        """Parse a wire payload; raise ContractError (or SchemaVersionError) naming the fault."""
        if len(payload) < 3 or payload[:2] != _MAGIC:
            raise ContractError(f"payload is not a {_KIND} (it does not start with {_MAGIC!r})")
        if payload[2] != TELEMETRY_SCHEMA_VERSION:
            raise SchemaVersionError(payload[2], TELEMETRY_SCHEMA_VERSION)
        if len(payload) != _RECORD.size:
            raise ContractError(f"{_KIND} payload is {len(payload)} bytes, not {_RECORD.size}")
        _, _, flags, vid, tick, *floats, bat, mode = _RECORD.unpack(payload)
        if flags & ~(_ARMED | _LANDED):
            raise ContractError(f"{_KIND}.flags = {flags:#04x} has bits other than armed, landed")
        if not math.isfinite(sum(floats, -floats[0])):  # one check for the twelve, mostly
            _check_finite(floats)
        return cls(
            vid,
            floats[0],
            (floats[1], floats[2], floats[3]),
            (floats[4], floats[5], floats[6]),
            (floats[7], floats[8], floats[9]),
            (floats[10], floats[11], floats[12]),
            bat,
            _mode_text(mode),
            bool(flags & _ARMED),
            bool(flags & _LANDED),
            tick,
        )


def encode_record(  # noqa: PLR0917  (VehicleTelemetry's fields, in its order)
    vehicle_id: int,
    sim_time_s: float,
    pos_enu_m: Vec3,
    vel_enu_m_s: Vec3,
    accel_enu_m_s2: Vec3,
    attitude_rpy_rad: Vec3,
    battery_pct: float,
    mode: str,
    armed: bool,
    landed: bool,
    tick: int = -1,
) -> bytes:
    """Return the wire payload of a VehicleTelemetry with these fields, without building one.

    A drone packs its state with this once per tick: a frozen dataclass sets each of its eleven
    fields through object.__setattr__, three quarters of what building and encoding one cost.
    Raise ContractError for a field the record cannot hold.
    """
    flags = (_ARMED if armed else 0) | (_LANDED if landed else 0)
    try:
        return _RECORD.pack(
            _MAGIC,
            TELEMETRY_SCHEMA_VERSION,
            flags,
            vehicle_id,
            tick,
            sim_time_s,
            *pos_enu_m,
            *vel_enu_m_s,
            *accel_enu_m_s2,
            *attitude_rpy_rad,
            battery_pct,
            _mode_bytes(mode),
        )
    except struct.error as exc:
        msg = f"{_KIND} of vehicle {vehicle_id!r} cannot be encoded: {exc}"
        raise ContractError(msg) from exc


@functools.lru_cache(maxsize=64)  # a handful of mode names
def _mode_bytes(mode: str) -> bytes:
    """Return the mode field: ASCII, at most 16 bytes, no NUL (the padding)."""
    if not (isinstance(mode, str) and mode.isascii() and 0 < len(mode) <= _MODE_BYTES):
        raise ContractError(f"{_KIND}.mode = {mode!r} is not 1-{_MODE_BYTES} ASCII characters")
    if "\0" in mode:
        raise ContractError(f"{_KIND}.mode = {mode!r} holds a NUL, the record's padding")
    return mode.encode("ascii")


def _mode_text(field: bytes) -> str:
    text = field.rstrip(b"\0")
    if not text or b"\0" in text or not text.isascii():
        raise ContractError(f"{_KIND}.mode = {field!r} is not 1-{_MODE_BYTES} ASCII characters")
    return text.decode("ascii")


def _check_finite(floats: list[float]) -> None:
    """Raise naming the first vector with a NaN or an infinity (a sum of large finite values
    overflows too, and passes here)."""
    for name, start in _VECTORS:
        vector = tuple(floats[start : start + 3])
        if not all(math.isfinite(x) for x in vector):
            raise ContractError(f"{_KIND}.{name} = {vector!r} is not finite")
