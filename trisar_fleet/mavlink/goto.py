"""Goto and mission commands: DO_REPOSITION, DO_CHANGE_SPEED, CONDITION_YAW, DO_SET_HOME,
MISSION_START, DO_SET_MISSION_CURRENT, and the guided goto of MISSION_ITEM(_INT) current = 2.

Each returns one `Reply` (commands.Commander sends the COMMAND_ACK). Positions: COMMAND_INT
carries lat/lon * 1e7 in x, y and z in its frame; COMMAND_LONG carries degrees in params 5, 6 and
an AMSL altitude in param 7 (PX4's reading; ArduPilot takes DO_REPOSITION only as COMMAND_INT).
NaN latitude / longitude / altitude keep the vehicle's own. Personality: PX4 flies a reposition
in HOLD (AUTO.LOITER), ArduCopter in GUIDED; MAV_DO_REPOSITION_FLAGS_CHANGE_MODE lets the
command switch to that mode, otherwise the vehicle must be in it already.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from typing import Protocol

from pymavlink.dialects.v20 import ardupilotmega as mavlink2

from trisar_fleet.contract.frames import GeodeticOrigin
from trisar_fleet.contract.personality import FlightMode, Personality
from trisar_fleet.mavlink.geo import (
    FRAME_GLOBAL,
    GLOBAL_FRAMES,
    TERRAIN_FRAMES,
    BadCoordinate,
    global_to_enu,
    lat_lon_e7,
)
from trisar_fleet.vehicle.types import Accepted, CommandOutcome, Refused, Vec3, VehicleState

CMD_CONDITION_YAW = 115
CMD_DO_CHANGE_SPEED = 178
CMD_DO_SET_HOME = 179
CMD_DO_REPOSITION = 192
CMD_DO_SET_MISSION_CURRENT = 224
CMD_MISSION_START = 300
CHANGE_MODE = mavlink2.MAV_DO_REPOSITION_FLAGS_CHANGE_MODE
GUIDED_GOTO = 2
GUIDED_ALTITUDE = 3  # ArduPilot: current = 3 changes only the altitude


class GotoVehicle(Protocol):
    """The part of the Vehicle these commands drive."""

    def state(self) -> VehicleState: ...
    def set_mode(self, mode: FlightMode) -> CommandOutcome: ...
    def goto(self, pos_enu_m: Vec3, yaw_ned_rad: float | None = None) -> CommandOutcome: ...
    def hold_at(self, pos_enu_m: Vec3, yaw_ned_rad: float | None = None) -> CommandOutcome: ...
    def change_speed(self, speed_type: float, speed_m_s: float) -> CommandOutcome: ...
    def condition_yaw(
        self, angle_deg: float, direction: float, relative: bool
    ) -> CommandOutcome: ...
    def set_home(self, pos_enu_m: Vec3 | None) -> CommandOutcome: ...
    def start_mission(self, first_seq: int = 0) -> CommandOutcome: ...
    def set_mission_current(self, seq: int) -> CommandOutcome: ...


Handler = Callable[[tuple[float, ...], int | None], CommandOutcome]


class GotoCommands:
    """The handlers, by command id; `frame` is COMMAND_INT's frame, None for COMMAND_LONG."""

    def __init__(
        self, vehicle: GotoVehicle, personality: Personality, origin: GeodeticOrigin
    ) -> None:
        self._vehicle = vehicle
        self._px4 = personality is Personality.PX4
        self._origin = origin
        self.handlers: dict[int, Handler] = {
            CMD_DO_REPOSITION: self._reposition,
            CMD_DO_CHANGE_SPEED: lambda p, f: vehicle.change_speed(p[0], p[1]),
            CMD_CONDITION_YAW: lambda p, f: vehicle.condition_yaw(p[0], p[2], p[3] != 0.0),
            CMD_DO_SET_HOME: self._set_home,
            CMD_MISSION_START: lambda p, f: vehicle.start_mission(_seq(p[0])),
            CMD_DO_SET_MISSION_CURRENT: self._set_current,
        }

    def position(
        self, p: tuple[float, ...], frame: int, *, scaled: bool, keep_missing: bool
    ) -> Vec3 | Refused:
        """Return the ENU point of params 5-7 (module doc); NaN keeps the vehicle's own.

        scaled: x, y are degrees * 1e7 (COMMAND_INT, MISSION_ITEM_INT), else degrees.
        """
        state = self._vehicle.state()
        here = state.pos_enu_m
        if frame in TERRAIN_FRAMES or frame not in GLOBAL_FRAMES:
            return Refused(f"Goto: frame {frame} not supported (no terrain, no local frames)")
        x, y, z = p[4], p[5], p[6]
        missing_xy = keep_missing and (math.isnan(x) or math.isnan(y))
        coords = (0, 0) if missing_xy else lat_lon_e7(x, y, scaled)
        if isinstance(coords, BadCoordinate):
            return Refused(f"Goto: {coords.reason}")
        alt = 0.0 if keep_missing and math.isnan(z) else z
        pos = global_to_enu(
            frame, coords[0], coords[1], alt, origin=self._origin, home_enu_m=state.home_enu_m
        )
        if isinstance(pos, BadCoordinate):
            return Refused(f"Goto: {pos.reason}")
        east, north, up = pos
        if missing_xy:
            east, north = here[0], here[1]
        if keep_missing and math.isnan(z):
            up = here[2]
        return east, north, up

    def guided_goto(
        self, current: int, frame: int, xyz: tuple[float, float, float], scaled: bool
    ) -> CommandOutcome:
        """MISSION_ITEM(_INT) with current = 2: fly there in GUIDED; 3: change altitude only."""
        p = (0.0, 0.0, 0.0, 0.0, float(xyz[0]), float(xyz[1]), xyz[2])
        target = self.position(p, frame, scaled=scaled, keep_missing=False)
        if isinstance(target, Refused):
            return target
        if current == GUIDED_ALTITUDE:
            here = self._vehicle.state().pos_enu_m
            target = (here[0], here[1], target[2])
        return self._vehicle.goto(target)

    def _command_position(
        self, p: tuple[float, ...], frame: int | None, keep_missing: bool
    ) -> Vec3 | Refused:
        """COMMAND_INT (frame given, scaled x, y) or COMMAND_LONG (degrees, AMSL)."""
        if frame is None:
            return self.position(p, FRAME_GLOBAL, scaled=False, keep_missing=keep_missing)
        return self.position(p, frame, scaled=True, keep_missing=keep_missing)

    def _reposition(self, p: tuple[float, ...], frame: int | None) -> CommandOutcome:
        target = self._command_position(p, frame, keep_missing=True)
        if isinstance(target, Refused):
            return target
        yaw = p[3] if math.isfinite(p[3]) else None  # radians, as MAVSDK sends it
        mode = FlightMode.HOLD if self._px4 else FlightMode.GUIDED
        flags = int(p[1]) if math.isfinite(p[1]) else 0
        if self._vehicle.state().mode is not mode:
            if not flags & CHANGE_MODE:
                return Refused(f"Reposition: not in {mode.name} (set CHANGE_MODE to switch)")
            if not self._px4:
                switched = self._vehicle.set_mode(mode)
                if isinstance(switched, Refused):
                    return switched
        if math.isfinite(p[0]) and p[0] > 0.0:
            self._vehicle.change_speed(1.0, p[0])
        if self._px4:
            return self._vehicle.hold_at(target, yaw)
        return self._vehicle.goto(target, yaw)

    def _set_home(self, p: tuple[float, ...], frame: int | None) -> CommandOutcome:
        if p[0] == 1.0:
            return self._vehicle.set_home(None)
        target = self._command_position(p, frame, keep_missing=False)
        if isinstance(target, Refused):
            return target
        return self._vehicle.set_home(target)

    def _set_current(self, p: tuple[float, ...], frame: int | None) -> CommandOutcome:
        if p[0] == -1.0:  # no change asked
            return Accepted()
        return self._vehicle.set_mission_current(_seq(p[0]))


def _seq(value: float) -> int:
    """Return a mission seq from a float param (-1 for anything that is not one)."""
    return int(value) if math.isfinite(value) and 0 <= value < 65536 else -1
