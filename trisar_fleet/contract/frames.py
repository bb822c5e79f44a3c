"""Every frame conversion of the project: local ENU <-> NED, and local ENU <-> WGS-84.

Scenario and ground-station logic work in local ENU metres (x east, y north, z up) about a geodetic
origin; MAVLink speaks NED (LOCAL_POSITION_NED, setpoints) and WGS-84 (GLOBAL_POSITION_INT). The
geodetic conversion is a local tangent plane on the WGS-84 ellipsoid (meridional and prime-vertical
radii of curvature at the origin), the flat-earth model ArduPilot and PX4 use for their local
frames; over the few kilometres a fleet flies it is exact to millimetres.

Imports nothing but numpy-free standard library, so both sides and every core can use it.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

WGS84_A_M = 6378137.0
WGS84_F = 1.0 / 298.257223563
WGS84_E2 = WGS84_F * (2.0 - WGS84_F)

Vec3 = tuple[float, float, float]
# math.radians and math.degrees multiply by these same doubles: the products are theirs, bit for
# bit, without a call each.
_RAD_PER_DEG = math.pi / 180.0
_DEG_PER_RAD = 180.0 / math.pi


@dataclass(frozen=True)
class GeodeticOrigin:
    """The geodetic point that local (0, 0, 0) stands on; alt_m is above mean sea level.

    Not slotted: the tangent plane at the origin is computed once, when it is built, and kept in
    the instance's dict (`_plane`), where copies and pickles carry it and dataclass fields,
    equality and repr do not see it. The FDM converts every control period.
    """

    lat_deg: float
    lon_deg: float
    alt_m: float

    def __post_init__(self) -> None:
        if not -90.0 < self.lat_deg < 90.0:
            raise ValueError(f"origin lat_deg = {self.lat_deg} is outside (-90, 90)")
        if not -180.0 <= self.lon_deg <= 180.0:
            raise ValueError(f"origin lon_deg = {self.lon_deg} is outside [-180, 180]")
        if not math.isfinite(self.alt_m):
            raise ValueError(f"origin alt_m = {self.alt_m} is not finite")
        object.__setattr__(self, "_plane", _plane_at(self.lat_deg))


def _plane_at(lat_deg: float) -> tuple[float, float, float]:
    """Return the meridional and prime-vertical radii (m) at a latitude, and its cosine."""
    s = math.sin(math.radians(lat_deg))
    w = math.sqrt(1.0 - WGS84_E2 * s * s)
    return WGS84_A_M * (1.0 - WGS84_E2) / (w**3), WGS84_A_M / w, math.cos(math.radians(lat_deg))


DEFAULT_ORIGIN = GeodeticOrigin(-35.363261, 149.165230, 584.0)  # ArduPilot SITL's CMAC field


def enu_to_ned(v: Vec3) -> Vec3:
    """Swap a local ENU vector (position or velocity) into NED."""
    return (v[1], v[0], -v[2])


def ned_to_enu(v: Vec3) -> Vec3:
    """Swap a local NED vector into ENU (the map is its own inverse up to the sign of z)."""
    return (v[1], v[0], -v[2])


def enu_to_geodetic(pos_enu_m: Vec3, origin: GeodeticOrigin) -> tuple[float, float, float]:
    """Return (lat_deg, lon_deg, alt_amsl_m) of a local ENU position."""
    r_meridian, r_normal, cos_lat = origin._plane  # type: ignore[attr-defined]
    lat = origin.lat_deg + pos_enu_m[1] / r_meridian * _DEG_PER_RAD
    lon = origin.lon_deg + pos_enu_m[0] / (r_normal * cos_lat) * _DEG_PER_RAD
    return lat, lon, origin.alt_m + pos_enu_m[2]


def geodetic_to_enu(lat_deg: float, lon_deg: float, alt_m: float, origin: GeodeticOrigin) -> Vec3:
    """Return the local ENU position of a geodetic point (alt_m above mean sea level)."""
    r_meridian, r_normal, cos_lat = origin._plane  # type: ignore[attr-defined]
    dlon = (lon_deg - origin.lon_deg + 180.0) % 360.0 - 180.0
    east = dlon * _RAD_PER_DEG * r_normal * cos_lat
    north = (lat_deg - origin.lat_deg) * _RAD_PER_DEG * r_meridian
    return east, north, alt_m - origin.alt_m


def yaw_enu_to_ned(yaw_enu_rad: float) -> float:
    """Heading: ENU yaw (from east, counter-clockwise) to NED yaw (from north, clockwise)."""
    return wrap_pi(math.pi / 2.0 - yaw_enu_rad)


def yaw_ned_to_enu(yaw_ned_rad: float) -> float:
    """Heading: NED yaw to ENU yaw; the map is its own inverse."""
    return wrap_pi(math.pi / 2.0 - yaw_ned_rad)


def wrap_pi(angle_rad: float) -> float:
    """Wrap an angle into [-pi, pi)."""
    return (angle_rad + math.pi) % (2.0 * math.pi) - math.pi


def body_to_ned(v_body: Vec3, yaw_ned_rad: float) -> Vec3:
    """Rotate a body-frame vector (forward, right, down; MAV_FRAME_BODY_NED) into local NED.

    Only the heading is applied, as ArduPilot and PX4 do for BODY_NED velocity setpoints: the
    vector is taken in the yaw-rotated, level frame of the vehicle.
    """
    c, s = math.cos(yaw_ned_rad), math.sin(yaw_ned_rad)
    return (c * v_body[0] - s * v_body[1], s * v_body[0] + c * v_body[1], v_body[2])
