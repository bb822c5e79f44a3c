"""The fleet telemetry schema: what every vehicle publishes on trisar/<fleet>/vehicle/<id>/state.

Versioned: a consumer that meets another TELEMETRY_SCHEMA_VERSION raises SchemaVersionError rather
than misreading fields. Positions and velocities are local ENU about the mission's origin; attitude
is the aviation convention (roll, pitch, yaw of the body in NED), as MAVLink ATTITUDE carries it.
"""

from __future__ import annotations

import functools
import json
import math
from dataclasses import dataclass

from trisar_fleet.contract import _json_wire as wire
from trisar_fleet.contract.frames import Vec3

TELEMETRY_SCHEMA_VERSION = 1
_KIND = "vehicle_state"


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
        """Return the wire payload."""
        return _encode_exact(self) or wire.dump(
            _KIND,
            TELEMETRY_SCHEMA_VERSION,
            {
                "id": self.vehicle_id,
                "t": self.sim_time_s,
                "pos": list(self.pos_enu_m),
                "vel": list(self.vel_enu_m_s),
                "acc": list(self.accel_enu_m_s2),
                "rpy": list(self.attitude_rpy_rad),
                "bat": self.battery_pct,
                "mode": self.mode,
                "armed": self.armed,
                "landed": self.landed,
                "tick": self.tick,
            },
        )

    @classmethod
    def decode(cls, payload: bytes) -> VehicleTelemetry:
        """Parse a wire payload; raise ContractError (or SchemaVersionError) if malformed."""
        obj = wire.load(payload, _KIND, TELEMETRY_SCHEMA_VERSION)
        return _decode_exact(obj) or cls._decode_checked(obj)

    @classmethod
    def _decode_checked(cls, obj: dict) -> VehicleTelemetry:
        """Field by field, converting what may be converted, naming the first bad field."""
        return cls(
            vehicle_id=wire.field(obj, "id", _KIND, int),
            sim_time_s=wire.field(obj, "t", _KIND, float),
            pos_enu_m=wire.vec3(obj, "pos", _KIND),
            vel_enu_m_s=wire.vec3(obj, "vel", _KIND),
            accel_enu_m_s2=wire.vec3(obj, "acc", _KIND),
            attitude_rpy_rad=wire.vec3(obj, "rpy", _KIND),
            battery_pct=wire.field(obj, "bat", _KIND, float),
            mode=wire.field(obj, "mode", _KIND, str),
            armed=wire.field(obj, "armed", _KIND, bool),
            landed=wire.field(obj, "landed", _KIND, bool),
            tick=wire.field(obj, "tick", _KIND, int),
        )


_EXACT_LAYOUT = (
    '{"kind":"%s","v":%d,"id":%d,"t":%s,"pos":[%s,%s,%s],"vel":[%s,%s,%s],"acc":[%s,%s,%s],'
    '"rpy":[%s,%s,%s],"bat":%s,"mode":%s,"armed":%s,"landed":%s,"tick":%d}'
)
_JSON_BOOL = {True: "true", False: "false"}
_json_str = functools.lru_cache(maxsize=64)(json.dumps)  # a handful of mode names


def _encode_exact(t: VehicleTelemetry) -> bytes | None:
    """Return the payload wire.dump writes, formatted directly, when every field has exactly
    the type the vehicle fills in and every number is finite (float repr is JSON's); None sends
    the sample to wire.dump. A drone encodes one sample per vehicle per lockstep tick: this is
    a fifth of the cost of the general path.
    """
    values = (t.sim_time_s, *t.pos_enu_m, *t.vel_enu_m_s, *t.accel_enu_m_s2, *t.attitude_rpy_rad)
    if not (
        len(values) == 13
        and all(type(v) is float for v in values)
        and type(t.battery_pct) is float
        and type(t.vehicle_id) is int
        and type(t.tick) is int
        and type(t.armed) is bool
        and type(t.landed) is bool
        and type(t.mode) is str
        and math.isfinite(sum(values) + t.battery_pct)
    ):
        return None
    return (
        _EXACT_LAYOUT
        % (
            _KIND,
            TELEMETRY_SCHEMA_VERSION,
            t.vehicle_id,
            *map(float.__repr__, values),
            float.__repr__(t.battery_pct),
            _json_str(t.mode),
            _JSON_BOOL[t.armed],
            _JSON_BOOL[t.landed],
            t.tick,
        )
    ).encode()


def _decode_exact(obj: dict) -> VehicleTelemetry | None:
    """Return the sample when every field has exactly the type the encoder writes and every
    vector is finite; None sends it to the field-by-field path (which converts or names the
    fault). A ground station decodes one sample per vehicle per step: this is a third of it.
    """
    try:
        vid, t, bat, tick = obj["id"], obj["t"], obj["bat"], obj["tick"]
        mode, armed, landed = obj["mode"], obj["armed"], obj["landed"]
        pos, vel, acc, rpy = obj["pos"], obj["vel"], obj["acc"], obj["rpy"]
    except KeyError:
        return None
    if not (
        type(vid) is int
        and type(tick) is int
        and type(t) is float
        and type(bat) is float
        and type(mode) is str
        and type(armed) is bool
        and type(landed) is bool
        and type(pos) is list
        and type(vel) is list
        and type(acc) is list
        and type(rpy) is list
        and len(pos) == len(vel) == len(acc) == len(rpy) == 3
    ):
        return None
    values = (*pos, *vel, *acc, *rpy)
    # a NaN or an infinity anywhere makes the sum non-finite (an overflowing sum of finite
    # values only costs the slow path)
    if not all(type(v) is float for v in values) or not math.isfinite(sum(values)):
        return None
    return VehicleTelemetry(
        vid,
        t,
        (pos[0], pos[1], pos[2]),
        (vel[0], vel[1], vel[2]),
        (acc[0], acc[1], acc[2]),
        (rpy[0], rpy[1], rpy[2]),
        bat,
        mode,
        armed,
        landed,
        tick,
    )
