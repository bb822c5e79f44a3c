"""Global positions on the wire (lat/lon, altitude by frame) to local ENU, and back.

One place for the altitude references MAVLink frames carry: GLOBAL / GLOBAL_INT altitudes are
above mean sea level, GLOBAL_RELATIVE_ALT(_INT) above home; terrain frames are refused (the
vehicle has no terrain). Integer messages carry degrees * 1e7 (`lat_e7`), float ones degrees.
Every conversion goes through contract.frames.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from trisar_fleet.contract.frames import GeodeticOrigin, Vec3, enu_to_geodetic, geodetic_to_enu

FRAME_GLOBAL = 0
FRAME_MISSION = 2
FRAME_GLOBAL_RELATIVE_ALT = 3
FRAME_GLOBAL_INT = 5
FRAME_GLOBAL_RELATIVE_ALT_INT = 6
FRAME_GLOBAL_TERRAIN_ALT = 10
FRAME_GLOBAL_TERRAIN_ALT_INT = 11
AMSL_FRAMES = frozenset({FRAME_GLOBAL, FRAME_GLOBAL_INT})
RELATIVE_FRAMES = frozenset({FRAME_GLOBAL_RELATIVE_ALT, FRAME_GLOBAL_RELATIVE_ALT_INT})
GLOBAL_FRAMES = AMSL_FRAMES | RELATIVE_FRAMES
TERRAIN_FRAMES = frozenset({FRAME_GLOBAL_TERRAIN_ALT, FRAME_GLOBAL_TERRAIN_ALT_INT})
LAT_E7_MAX = 900_000_000
LON_E7_MAX = 1_800_000_000


@dataclass(frozen=True, slots=True)
class BadCoordinate:
    """Why a coordinate is unusable; `axis` is 'x' (latitude), 'y' (longitude) or 'z'."""

    axis: str
    reason: str


def lat_lon_e7(x: float, y: float, scaled: bool) -> tuple[int, int] | BadCoordinate:
    """Return (lat_e7, lon_e7) of a message's x, y (scaled: already degrees * 1e7)."""
    if not math.isfinite(x):
        return BadCoordinate("x", f"latitude {x} is not a number")
    if not math.isfinite(y):
        return BadCoordinate("y", f"longitude {y} is not a number")
    lat = round(x) if scaled else round(x * 1e7)
    lon = round(y) if scaled else round(y * 1e7)
    if abs(lat) > LAT_E7_MAX:
        return BadCoordinate("x", f"latitude {lat / 1e7:g} deg is outside [-90, 90]")
    if abs(lon) > LON_E7_MAX:
        return BadCoordinate("y", f"longitude {lon / 1e7:g} deg is outside [-180, 180]")
    return lat, lon


def height_enu_m(
    frame: int, z: float, origin: GeodeticOrigin, home_enu_m: Vec3
) -> float | BadCoordinate:
    """Return the local ENU height of a frame's altitude z."""
    if not math.isfinite(z):
        return BadCoordinate("z", f"altitude {z} is not a number")
    if frame in AMSL_FRAMES:
        return z - origin.alt_m
    if frame in RELATIVE_FRAMES:
        return home_enu_m[2] + z
    return BadCoordinate("z", f"frame {frame} is not a global frame this vehicle flies")


def global_to_enu(
    frame: int,
    lat_e7: int,
    lon_e7: int,
    z: float,
    *,
    origin: GeodeticOrigin,
    home_enu_m: Vec3,
) -> Vec3 | BadCoordinate:
    """Return the local ENU point of a global position in a frame."""
    height = height_enu_m(frame, z, origin, home_enu_m)
    if isinstance(height, BadCoordinate):
        return height
    east, north, _ = geodetic_to_enu(lat_e7 / 1e7, lon_e7 / 1e7, origin.alt_m, origin)
    return east, north, height


def xy_enu_m(lat_e7: int, lon_e7: int, origin: GeodeticOrigin) -> tuple[float, float]:
    """Return the local east, north of a latitude and longitude."""
    east, north, _ = geodetic_to_enu(lat_e7 / 1e7, lon_e7 / 1e7, origin.alt_m, origin)
    return east, north


def enu_to_global_e7(pos_enu_m: Vec3, origin: GeodeticOrigin) -> tuple[int, int, float]:
    """Return (lat_e7, lon_e7, alt AMSL m) of a local ENU point."""
    lat, lon, alt = enu_to_geodetic(pos_enu_m, origin)
    return round(lat * 1e7), round(lon * 1e7), alt
