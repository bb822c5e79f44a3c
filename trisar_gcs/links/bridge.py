"""Fold a MAVLink vehicle's standard telemetry into fleet-bus VehicleTelemetry samples.

What `trisar bridge` runs for a vehicle that has no Zenoh of its own (a real autopilot, ArduPilot
or PX4 SITL): position and velocity from GLOBAL_POSITION_INT about the mission's geodetic origin
(or LOCAL_POSITION_NED when no origin is given), attitude from ATTITUDE, battery from
BATTERY_STATUS or SYS_STATUS, mode and armed from the heartbeat, landed from EXTENDED_SYS_STATE.
Acceleration is the finite difference of successive velocities over time_boot_ms. Pure: the
messages are pymavlink objects read by attribute, passed in by the link.
"""

from __future__ import annotations

import math
from typing import Any

from trisar_fleet.contract.frames import GeodeticOrigin, Vec3, geodetic_to_enu, ned_to_enu
from trisar_fleet.contract.personality import FlightMode
from trisar_fleet.contract.telemetry import VehicleTelemetry

LANDED_ON_GROUND = 1  # MAV_LANDED_STATE_ON_GROUND
_CM = 0.01
_MM = 0.001
_E7 = 1e-7


class TelemetryAssembler:
    """Keeps the latest of each telemetry message; `take` returns a sample per position fix."""

    def __init__(self, vehicle_id: int, origin: GeodeticOrigin | None) -> None:
        self.vehicle_id = vehicle_id
        self.origin = origin
        self._rpy: Vec3 = (0.0, 0.0, 0.0)
        self._battery_pct = math.nan
        self._landed = True
        self._mode = FlightMode.MANUAL.value
        self._armed = False
        self._last: tuple[float, Vec3] | None = None  # (time s, velocity ENU)

    def take(self, msg: Any) -> VehicleTelemetry | None:
        """Fold one message in; return a sample when it brought a new position."""
        kind = msg.get_type()
        if kind == "HEARTBEAT":
            self._armed = bool(msg.base_mode & 128)  # MAV_MODE_FLAG_SAFETY_ARMED
        elif kind == "ATTITUDE":
            self._rpy = (msg.roll, msg.pitch, msg.yaw)
        elif kind in ("BATTERY_STATUS", "SYS_STATUS") and msg.battery_remaining >= 0:
            self._battery_pct = float(msg.battery_remaining)
        elif kind == "EXTENDED_SYS_STATE":
            self._landed = msg.landed_state == LANDED_ON_GROUND
        elif kind == "GLOBAL_POSITION_INT" and self.origin is not None:
            pos = geodetic_to_enu(msg.lat * _E7, msg.lon * _E7, msg.alt * _MM, self.origin)
            vel = ned_to_enu((msg.vx * _CM, msg.vy * _CM, msg.vz * _CM))
            return self._sample(msg.time_boot_ms * _MM, pos, vel)
        elif kind == "LOCAL_POSITION_NED" and self.origin is None:
            pos = ned_to_enu((msg.x, msg.y, msg.z))
            vel = ned_to_enu((msg.vx, msg.vy, msg.vz))
            return self._sample(msg.time_boot_ms * _MM, pos, vel)
        return None

    def set_mode(self, mode: FlightMode | None) -> None:
        """Take the heartbeat's mode as the link decoded it (None: one the GCS does not fly)."""
        self._mode = (mode or FlightMode.MANUAL).value

    def _sample(self, t_s: float, pos: Vec3, vel: Vec3) -> VehicleTelemetry:
        acc: Vec3 = (0.0, 0.0, 0.0)
        if self._last is not None and t_s > self._last[0]:
            dt = t_s - self._last[0]
            prev = self._last[1]
            acc = ((vel[0] - prev[0]) / dt, (vel[1] - prev[1]) / dt, (vel[2] - prev[2]) / dt)
        self._last = (t_s, vel)
        battery = 100.0 if math.isnan(self._battery_pct) else self._battery_pct
        return VehicleTelemetry(
            vehicle_id=self.vehicle_id,
            sim_time_s=t_s,
            pos_enu_m=pos,
            vel_enu_m_s=vel,
            accel_enu_m_s2=acc,
            attitude_rpy_rad=self._rpy,
            battery_pct=battery,
            mode=self._mode,
            armed=self._armed,
            landed=self._landed,
        )
