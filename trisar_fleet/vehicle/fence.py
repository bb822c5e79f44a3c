"""Uploaded geofences: inclusion and exclusion polygons and circles, in local ENU.

Pure. Built from the stored fence items (`mission.MissionStore`, type FENCE); the failsafe
monitor asks `contains(pos)` of the uploaded zones together with the mission box
(`types.Geofence`). As ArduPilot's fence: the vehicle must be inside every inclusion zone and
outside every exclusion zone (altitude is the box's ceiling; zones are horizontal). A fence
return point is stored and downloaded but not flown: RTL goes home or to a rally point.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from trisar_fleet.vehicle.mission import CIRCLE_COMMANDS, POLYGON_COMMANDS, Cmd, MissionItem
from trisar_fleet.vehicle.types import Geofence, Vec3

Point2 = tuple[float, float]


@dataclass(frozen=True, slots=True)
class FenceZone:
    """One zone: a polygon (vertices, ENU metres) or a circle (centre and radius)."""

    inclusion: bool
    vertices: tuple[Point2, ...] = ()
    centre: Point2 = (0.0, 0.0)
    radius_m: float = 0.0

    def inside(self, x: float, y: float) -> bool:
        """Return whether the horizontal point lies inside the zone."""
        if not self.vertices:
            return math.hypot(x - self.centre[0], y - self.centre[1]) <= self.radius_m
        return point_in_polygon(x, y, self.vertices)


def point_in_polygon(x: float, y: float, vertices: tuple[Point2, ...]) -> bool:
    """Return whether (x, y) is inside the polygon (even-odd ray casting)."""
    inside = False
    n = len(vertices)
    for i in range(n):
        (x1, y1), (x2, y2) = vertices[i], vertices[(i + 1) % n]
        if (y1 > y) != (y2 > y):
            x_cross = x1 + (y - y1) * (x2 - x1) / (y2 - y1)
            if x < x_cross:
                inside = not inside
    return inside


def zones_of(items: tuple[MissionItem, ...]) -> tuple[FenceZone, ...]:
    """Return the zones a checked fence plan describes (see mission.check_plan)."""
    zones: list[FenceZone] = []
    i = 0
    while i < len(items):
        item = items[i]
        pos = item.xy_enu_m
        if item.command in POLYGON_COMMANDS:
            n = int(item.params[0])
            verts = tuple(v.xy_enu_m for v in items[i : i + n] if v.xy_enu_m is not None)
            zones.append(FenceZone(item.command == Cmd.NAV_FENCE_POLYGON_VERTEX_INCLUSION, verts))
            i += n
            continue
        if item.command in CIRCLE_COMMANDS and pos is not None:
            inclusion = item.command == Cmd.NAV_FENCE_CIRCLE_INCLUSION
            zones.append(FenceZone(inclusion, centre=(pos[0], pos[1]), radius_m=item.params[0]))
        i += 1
    return tuple(zones)


@dataclass(frozen=True, slots=True)
class CombinedFence:
    """The mission box (if any) and the uploaded zones, asked as one fence."""

    box: Geofence | None
    zones: tuple[FenceZone, ...]

    def contains(self, pos_enu_m: Vec3) -> bool:
        """Return True inside the box, inside every inclusion and outside every exclusion."""
        if self.box is not None and not self.box.contains(pos_enu_m):
            return False
        x, y = pos_enu_m[0], pos_enu_m[1]
        return all(zone.inside(x, y) == zone.inclusion for zone in self.zones)
