"""Mission, fence and rally items as a ground station plans them, and their validation.

One `PlanItem` is one MAVLink mission item (MISSION_ITEM_INT's fields) in SI and degrees: for
global frames x = latitude and y = longitude in degrees and z the altitude in metres of the frame
(above home for GLOBAL_RELATIVE_ALT, above mean sea level for GLOBAL). A `Plan` holds the three
lists of the mission protocol (mavlink.io "Mission Protocol", mission_type 0, 1, 2) and the
planned home.

Sequence numbers follow the ground-station convention shared by QGroundControl's `.plan` files and
the `QGC WPL 110` text files: home is item 0 and the first mission item is 1, so a DO_JUMP's
param1 counts from home; the MAVLink adapter shifts it where the vehicle (PX4) keeps no home item.

Pure: imports no pymavlink (numbers here are MAVLink's; a unit test checks them against
pymavlink's dialect).
"""

from __future__ import annotations

import enum
import math
from dataclasses import dataclass, field

# MAV_FRAME values a plan may use.
FRAME_GLOBAL = 0
FRAME_LOCAL_NED = 1
FRAME_MISSION = 2
FRAME_GLOBAL_RELATIVE_ALT = 3
FRAME_LOCAL_ENU = 4
FRAME_GLOBAL_INT = 5
FRAME_GLOBAL_RELATIVE_ALT_INT = 6
FRAME_LOCAL_OFFSET_NED = 7
FRAME_GLOBAL_TERRAIN_ALT = 10
FRAME_GLOBAL_TERRAIN_ALT_INT = 11
GLOBAL_FRAMES = frozenset(
    {
        FRAME_GLOBAL,
        FRAME_GLOBAL_RELATIVE_ALT,
        FRAME_GLOBAL_INT,
        FRAME_GLOBAL_RELATIVE_ALT_INT,
        FRAME_GLOBAL_TERRAIN_ALT,
        FRAME_GLOBAL_TERRAIN_ALT_INT,
    }
)
KNOWN_FRAMES = GLOBAL_FRAMES | {FRAME_LOCAL_NED, FRAME_MISSION, FRAME_LOCAL_ENU, 7, 8, 9, 12, 13}

# MAV_CMD values the plan readers and writers treat specially.
CMD_NAV_WAYPOINT = 16
CMD_NAV_LOITER_UNLIM = 17
CMD_NAV_LOITER_TIME = 19
CMD_NAV_RETURN_TO_LAUNCH = 20
CMD_NAV_LAND = 21
CMD_NAV_TAKEOFF = 22
CMD_DO_JUMP = 177
CMD_DO_CHANGE_SPEED = 178
CMD_NAV_FENCE_RETURN_POINT = 5000
CMD_NAV_FENCE_POLYGON_VERTEX_INCLUSION = 5001
CMD_NAV_FENCE_POLYGON_VERTEX_EXCLUSION = 5002
CMD_NAV_FENCE_CIRCLE_INCLUSION = 5003
CMD_NAV_FENCE_CIRCLE_EXCLUSION = 5004
CMD_NAV_RALLY_POINT = 5100
FENCE_POLYGON_COMMANDS = frozenset(
    {CMD_NAV_FENCE_POLYGON_VERTEX_INCLUSION, CMD_NAV_FENCE_POLYGON_VERTEX_EXCLUSION}
)
FENCE_CIRCLE_COMMANDS = frozenset({CMD_NAV_FENCE_CIRCLE_INCLUSION, CMD_NAV_FENCE_CIRCLE_EXCLUSION})
FENCE_COMMANDS = FENCE_POLYGON_COMMANDS | FENCE_CIRCLE_COMMANDS | {CMD_NAV_FENCE_RETURN_POINT}
RALLY_COMMANDS = frozenset({CMD_NAV_RALLY_POINT})
MAX_COMMAND = 65535


class MissionType(enum.Enum):
    """The three item lists of the mission protocol, valued as MAV_MISSION_TYPE."""

    MISSION = 0
    FENCE = 1
    RALLY = 2

    @property
    def label(self) -> str:
        """Return the lower-case name the CLI and the files use."""
        return self.name.lower()


@dataclass(frozen=True, slots=True)
class PlanItem:
    """One mission item; x, y, z are latitude_deg, longitude_deg, altitude_m in global frames."""

    command: int
    frame: int = FRAME_GLOBAL_RELATIVE_ALT
    param1: float = 0.0
    param2: float = 0.0
    param3: float = 0.0
    param4: float = 0.0
    x: float = 0.0
    y: float = 0.0
    z: float = 0.0
    autocontinue: bool = True
    current: bool = False

    @property
    def params(self) -> tuple[float, float, float, float, float, float, float]:
        """Return the seven MAVLink parameters (param5..7 are x, y, z)."""
        return (self.param1, self.param2, self.param3, self.param4, self.x, self.y, self.z)


@dataclass(frozen=True, slots=True)
class HomePosition:
    """Where the plan expects home: degrees and metres above mean sea level."""

    lat_deg: float
    lon_deg: float
    alt_m: float


@dataclass(frozen=True, slots=True)
class Plan:
    """A flight plan: mission items (home not included), fence items, rally points, home."""

    mission: tuple[PlanItem, ...] = ()
    fence: tuple[PlanItem, ...] = ()
    rally: tuple[PlanItem, ...] = ()
    home: HomePosition | None = None
    cruise_speed_m_s: float | None = field(default=None, compare=False)

    def items(self, kind: MissionType) -> tuple[PlanItem, ...]:
        """Return the item list of one mission type."""
        if kind is MissionType.MISSION:
            return self.mission
        return self.fence if kind is MissionType.FENCE else self.rally

    def kinds(self) -> tuple[MissionType, ...]:
        """Return the mission types this plan has items for (mission always)."""
        return tuple(k for k in MissionType if k is MissionType.MISSION or self.items(k))


def item_problem(item: PlanItem, kind: MissionType) -> tuple[str, str] | None:
    """Return (field, message) of the first thing wrong with an item of a kind, or None.

    Field names are MAVLink's (command, frame, x/latitude, ...), so a reader can prefix its path.
    """
    if not 0 <= item.command <= MAX_COMMAND:
        return "command", f"{item.command} is not a MAV_CMD (0..{MAX_COMMAND})"
    if item.frame not in KNOWN_FRAMES:
        return "frame", f"{item.frame} is not a MAV_FRAME a mission item may use"
    if kind is MissionType.FENCE and item.command not in FENCE_COMMANDS:
        return "command", f"{item.command} is not a fence command (5000..5004)"
    if kind is MissionType.RALLY and item.command not in RALLY_COMMANDS:
        return "command", f"{item.command} is not a rally point (MAV_CMD_NAV_RALLY_POINT 5100)"
    if kind is MissionType.MISSION and item.command in FENCE_COMMANDS | RALLY_COMMANDS:
        return "command", f"{item.command} is a fence or rally command, not a mission item"
    if item.frame in GLOBAL_FRAMES:
        if not (math.isfinite(item.x) and -90.0 <= item.x <= 90.0):
            return "x/latitude", f"{item.x} is not a latitude in [-90, 90]"
        if not (math.isfinite(item.y) and -180.0 <= item.y <= 180.0):
            return "y/longitude", f"{item.y} is not a longitude in [-180, 180]"
    elif not (math.isfinite(item.x) and math.isfinite(item.y)):
        return "x", f"({item.x}, {item.y}) is not finite"
    if math.isinf(item.z):
        return "z/altitude", f"{item.z} is not an altitude (NaN, 'unchanged', is allowed)"
    for name in ("param1", "param2", "param3", "param4"):
        if math.isinf(getattr(item, name)):
            return name, "is infinite (NaN means 'unchanged'; infinity means nothing)"
    if item.command in FENCE_POLYGON_COMMANDS and not item.param1 >= 3:
        return "param1", f"vertex count {item.param1} is below 3"
    if item.command in FENCE_CIRCLE_COMMANDS and not item.param1 > 0:
        return "param1", f"circle radius {item.param1} m is not positive"
    return None


def jump_problem(items: tuple[PlanItem, ...]) -> tuple[int, str] | None:
    """Return (index, message) of a DO_JUMP whose target (param1, home = 0) is not an item."""
    for i, item in enumerate(items):
        if item.command == CMD_DO_JUMP:
            target = item.param1
            if not (math.isfinite(target) and target == int(target) and 1 <= target <= len(items)):
                return i, f"DO_JUMP target {target} is not an item seq in 1..{len(items)}"
    return None
