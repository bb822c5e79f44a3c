"""MISSION_ITEM / MISSION_ITEM_INT to the vehicle's MissionItem, and back to MISSION_ITEM_INT.

Pure. Wire checks live here (frame, latitude, longitude, altitude, mission type); what the items
mean is checked by the vehicle (`vehicle.mission.check_plan`). Both answer a MAV_MISSION_RESULT.
Items that carry a position need a global frame (GLOBAL(_INT) AMSL, GLOBAL_RELATIVE_ALT(_INT)
above home); terrain and local frames are UNSUPPORTED_FRAME. Items without a position (DO_*,
RETURN_TO_LAUNCH) take any of those or MAV_FRAME_MISSION. Latitude and longitude 0 mean "where
the vehicle is" (ArduPilot's convention), so no position is decoded for them.
"""

from __future__ import annotations

import math

from trisar_fleet.contract.frames import GeodeticOrigin, Vec3
from trisar_fleet.contract.mission_wire import WireItem
from trisar_fleet.mavlink.geo import (
    AMSL_FRAMES,
    FRAME_GLOBAL,
    FRAME_MISSION,
    GLOBAL_FRAMES,
    RELATIVE_FRAMES,
    BadCoordinate,
    enu_to_global_e7,
    lat_lon_e7,
    xy_enu_m,
)
from trisar_fleet.vehicle.mission import (
    Cmd,
    MissionItem,
    MissionRefusal,
    MissionResult,
    MissionType,
)

POSITIONAL = frozenset(
    {
        Cmd.NAV_WAYPOINT,
        Cmd.NAV_LOITER_UNLIM,
        Cmd.NAV_LOITER_TIME,
        Cmd.NAV_LAND,
        Cmd.NAV_TAKEOFF,
        Cmd.NAV_RALLY_POINT,
        Cmd.NAV_FENCE_RETURN_POINT,
        Cmd.NAV_FENCE_POLYGON_VERTEX_INCLUSION,
        Cmd.NAV_FENCE_POLYGON_VERTEX_EXCLUSION,
        Cmd.NAV_FENCE_CIRCLE_INCLUSION,
        Cmd.NAV_FENCE_CIRCLE_EXCLUSION,
    }
)
_AXIS_RESULT = {
    "x": MissionResult.INVALID_PARAM5_X,
    "y": MissionResult.INVALID_PARAM6_Y,
    "z": MissionResult.INVALID_PARAM7,
}


def mission_type_of(number: int) -> MissionType | None:
    """Return the MissionType of a mission_type field, None for one the vehicle has not."""
    try:
        return MissionType(number)
    except ValueError:
        return None


def decode_item(wire: WireItem, origin: GeodeticOrigin) -> MissionItem | MissionRefusal:
    """Return the vehicle's item of a wire item, or the MAV_MISSION_RESULT refusing it."""
    kind = mission_type_of(wire.mission_type)
    if kind is None:
        return MissionRefusal(
            MissionResult.UNSUPPORTED, f"mission type {wire.mission_type}", wire.seq
        )
    positional = wire.command in POSITIONAL
    allowed = GLOBAL_FRAMES if positional else GLOBAL_FRAMES | {FRAME_MISSION}
    if wire.frame not in allowed:
        return MissionRefusal(
            MissionResult.UNSUPPORTED_FRAME,
            f"item {wire.seq}: frame {wire.frame} not supported for command {wire.command}",
            wire.seq,
        )
    lat = lon = 0
    xy: tuple[float, float] | None = None
    if positional:
        coords = lat_lon_e7(wire.x, wire.y, wire.scaled)
        if isinstance(coords, BadCoordinate):
            return _refuse(wire.seq, coords)
        lat, lon = coords
        if (lat, lon) != (0, 0):
            xy = xy_enu_m(lat, lon, origin)
    if positional and not math.isfinite(wire.z):
        return _refuse(wire.seq, BadCoordinate("z", f"altitude {wire.z} is not a number"))
    above_home = wire.frame in RELATIVE_FRAMES
    alt = wire.z - origin.alt_m if wire.frame in AMSL_FRAMES else wire.z
    alt = alt if math.isfinite(alt) else 0.0  # items without a position may leave z NaN
    return MissionItem(
        seq=wire.seq,
        command=wire.command,
        frame=wire.frame,
        params=wire.params,
        x=lat,
        y=lon,
        z=wire.z,
        autocontinue=bool(wire.autocontinue),
        xy_enu_m=xy,
        alt_m=alt,
        alt_above_home=above_home,
        mission_type=kind,
    )


def _refuse(seq: int, bad: BadCoordinate) -> MissionRefusal:
    return MissionRefusal(_AXIS_RESULT[bad.axis], f"item {seq}: {bad.reason}", seq)


def wire_of(item: MissionItem, current: bool) -> WireItem:
    """Return the MISSION_ITEM_INT fields that give back exactly what was uploaded."""
    return WireItem(
        seq=item.seq,
        frame=item.frame,
        command=item.command,
        current=int(current),
        autocontinue=int(item.autocontinue),
        params=item.params,
        x=item.x,
        y=item.y,
        z=item.z,
        mission_type=int(item.mission_type),
        scaled=True,
    )


def home_wire(home_enu_m: Vec3, origin: GeodeticOrigin, current: bool) -> WireItem:
    """Return ArduPilot's seq-0 home item: NAV_WAYPOINT at home, AMSL (MAV_FRAME_GLOBAL)."""
    lat, lon, alt = enu_to_global_e7(home_enu_m, origin)
    return WireItem(
        seq=0,
        frame=FRAME_GLOBAL,
        command=Cmd.NAV_WAYPOINT,
        current=int(current),
        autocontinue=1,
        params=(0.0, 0.0, 0.0, 0.0),
        x=lat,
        y=lon,
        z=alt,
        mission_type=int(MissionType.MISSION),
        scaled=True,
    )
