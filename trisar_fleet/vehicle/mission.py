"""The vehicle's mission store: mission, fence and rally items, and the checks a plan must pass.

Pure. An item keeps its wire form (command, frame, params, x, y, z as MISSION_ITEM_INT carries
them) so a download returns exactly what was uploaded, plus its position decoded into local ENU by
the endpoint (`xy_enu_m`, None where the item names none or lat/lon are 0, meaning "here", and
`alt_m`).
Command, result and mission-type numbers are MAVLink's (MAV_CMD, MAV_MISSION_RESULT,
MAV_MISSION_TYPE), as `Severity` carries MAV_SEVERITY. A plan is checked as a whole before it
replaces the stored one, so a refused upload leaves the store exactly as it was.
"""

from __future__ import annotations

import enum
import math
from dataclasses import dataclass


class MissionType(enum.IntEnum):
    """MAV_MISSION_TYPE: which list an item belongs to."""

    MISSION = 0
    FENCE = 1
    RALLY = 2


class MissionResult(enum.IntEnum):
    """MAV_MISSION_RESULT: the answer a MISSION_ACK carries."""

    ACCEPTED = 0
    ERROR = 1
    UNSUPPORTED_FRAME = 2
    UNSUPPORTED = 3
    NO_SPACE = 4
    INVALID = 5
    INVALID_PARAM1 = 6
    INVALID_PARAM2 = 7
    INVALID_PARAM3 = 8
    INVALID_PARAM4 = 9
    INVALID_PARAM5_X = 10
    INVALID_PARAM6_Y = 11
    INVALID_PARAM7 = 12
    INVALID_SEQUENCE = 13
    DENIED = 14
    OPERATION_CANCELLED = 15


class Cmd(enum.IntEnum):
    """The MAV_CMD numbers the vehicle stores or flies."""

    NAV_WAYPOINT = 16
    NAV_LOITER_UNLIM = 17
    NAV_LOITER_TIME = 19
    NAV_RETURN_TO_LAUNCH = 20
    NAV_LAND = 21
    NAV_TAKEOFF = 22
    DO_JUMP = 177
    DO_CHANGE_SPEED = 178
    NAV_FENCE_RETURN_POINT = 5000
    NAV_FENCE_POLYGON_VERTEX_INCLUSION = 5001
    NAV_FENCE_POLYGON_VERTEX_EXCLUSION = 5002
    NAV_FENCE_CIRCLE_INCLUSION = 5003
    NAV_FENCE_CIRCLE_EXCLUSION = 5004
    NAV_RALLY_POINT = 5100


NAV_COMMANDS = frozenset(
    {
        Cmd.NAV_WAYPOINT,
        Cmd.NAV_LOITER_UNLIM,
        Cmd.NAV_LOITER_TIME,
        Cmd.NAV_RETURN_TO_LAUNCH,
        Cmd.NAV_LAND,
        Cmd.NAV_TAKEOFF,
    }
)
ALLOWED: dict[MissionType, frozenset[int]] = {
    MissionType.MISSION: frozenset(NAV_COMMANDS | {Cmd.DO_JUMP, Cmd.DO_CHANGE_SPEED}),
    MissionType.FENCE: frozenset(
        {
            Cmd.NAV_FENCE_RETURN_POINT,
            Cmd.NAV_FENCE_POLYGON_VERTEX_INCLUSION,
            Cmd.NAV_FENCE_POLYGON_VERTEX_EXCLUSION,
            Cmd.NAV_FENCE_CIRCLE_INCLUSION,
            Cmd.NAV_FENCE_CIRCLE_EXCLUSION,
        }
    ),
    MissionType.RALLY: frozenset({Cmd.NAV_RALLY_POINT}),
}
POLYGON_COMMANDS = frozenset(
    {Cmd.NAV_FENCE_POLYGON_VERTEX_INCLUSION, Cmd.NAV_FENCE_POLYGON_VERTEX_EXCLUSION}
)
CIRCLE_COMMANDS = frozenset({Cmd.NAV_FENCE_CIRCLE_INCLUSION, Cmd.NAV_FENCE_CIRCLE_EXCLUSION})
NEEDS_POSITION = frozenset(
    {Cmd.NAV_WAYPOINT, Cmd.NAV_RALLY_POINT, Cmd.NAV_FENCE_RETURN_POINT}
    | POLYGON_COMMANDS
    | CIRCLE_COMMANDS
)
NEEDS_ALTITUDE = frozenset((NAV_COMMANDS - {Cmd.NAV_RETURN_TO_LAUNCH}) | {Cmd.NAV_RALLY_POINT})
CAPACITY: dict[MissionType, int] = {
    MissionType.MISSION: 1000,
    MissionType.FENCE: 200,
    MissionType.RALLY: 50,
}
MAX_SPEED_M_S = 50.0
MAX_HOLD_S = 86400.0


@dataclass(frozen=True, slots=True)
class MissionItem:
    """One stored item: its wire form and its decoded position.

    xy_enu_m: local ENU east, north; None: no position ("here"). alt_m: local ENU height, or
    metres above home when alt_above_home (relative frames, resolved against home when flown).
    """

    seq: int
    command: int
    frame: int
    params: tuple[float, float, float, float]
    x: int
    y: int
    z: float
    autocontinue: bool
    xy_enu_m: tuple[float, float] | None
    alt_m: float
    alt_above_home: bool
    mission_type: MissionType = MissionType.MISSION


@dataclass(frozen=True, slots=True)
class MissionRefusal:
    """Why a plan (or one item of it) is not stored: the MISSION_ACK result and a reason."""

    result: MissionResult
    reason: str
    seq: int = -1


def check_item(item: MissionItem, count: int) -> MissionRefusal | None:
    """Return why one item may not be stored in a plan of `count` items, or None."""
    where = f"item {item.seq}"
    if item.command not in ALLOWED[item.mission_type]:
        kind = item.mission_type.name.lower()
        return MissionRefusal(
            MissionResult.UNSUPPORTED, f"{where}: command {item.command} not in a {kind}", item.seq
        )
    for i, value in enumerate(item.params):
        if math.isinf(value):
            return MissionRefusal(
                MissionResult(MissionResult.INVALID_PARAM1 + i),
                f"{where}: param{i + 1} {value}",
                item.seq,
            )
    if item.command in NEEDS_ALTITUDE and not math.isfinite(item.z):
        return MissionRefusal(MissionResult.INVALID_PARAM7, f"{where}: z {item.z}", item.seq)
    if item.command in NEEDS_POSITION and item.xy_enu_m is None:
        return MissionRefusal(
            MissionResult.INVALID_PARAM5_X, f"{where}: needs a latitude and longitude", item.seq
        )
    return _check_params(item, count)


def _bad(item: MissionItem, param: int, what: str) -> MissionRefusal:
    result = MissionResult(MissionResult.INVALID_PARAM1 + param - 1)
    return MissionRefusal(result, f"item {item.seq}: {what}", item.seq)


def _check_params(item: MissionItem, count: int) -> MissionRefusal | None:
    p1, p2, _, _ = item.params
    cmd = item.command
    if cmd in (Cmd.NAV_WAYPOINT, Cmd.NAV_LOITER_TIME) and not (
        math.isnan(p1) or 0.0 <= p1 <= MAX_HOLD_S
    ):
        return _bad(item, 1, f"hold / loiter time {p1} s outside [0, {MAX_HOLD_S:g}]")
    if cmd == Cmd.NAV_LOITER_TIME and math.isnan(p1):
        return _bad(item, 1, "loiter time is not a number")
    if cmd == Cmd.NAV_WAYPOINT and not (math.isnan(p2) or 0.0 <= p2 <= 1000.0):
        return _bad(item, 2, f"acceptance radius {p2} m outside [0, 1000]")
    if cmd == Cmd.DO_JUMP:
        if not (math.isfinite(p1) and p1 == int(p1) and 0 <= p1 < count and p1 != item.seq):
            return _bad(item, 1, f"jump target {p1} is no other item of the {count}")
        if not (math.isfinite(p2) and p2 == int(p2) and p2 >= -1):
            return _bad(item, 2, f"repeat count {p2} is not -1 (forever) or >= 0")
    if cmd == Cmd.DO_CHANGE_SPEED and not (math.isfinite(p2) and -2.0 <= p2 <= MAX_SPEED_M_S):
        return _bad(item, 2, f"speed {p2} m/s outside [-2, {MAX_SPEED_M_S:g}]")
    if cmd in CIRCLE_COMMANDS and not (math.isfinite(p1) and 0.0 < p1 <= 100_000.0):
        return _bad(item, 1, f"circle radius {p1} m is not > 0")
    if cmd in POLYGON_COMMANDS and not (math.isfinite(p1) and p1 == int(p1) and p1 >= 3):
        return _bad(item, 1, f"polygon vertex count {p1} is not an integer >= 3")
    return None


def check_plan(
    mission_type: MissionType, items: list[MissionItem], first_checked: int = 0
) -> MissionRefusal | None:
    """Return why a complete plan may not replace the stored one, or None (it may).

    Items before first_checked are stored unchecked: ArduPilot's seq 0 is home, which the
    vehicle reports itself, whatever a client uploads there.
    """
    if len(items) > CAPACITY[mission_type]:
        return MissionRefusal(
            MissionResult.NO_SPACE, f"{len(items)} items > {CAPACITY[mission_type]}"
        )
    for seq, item in enumerate(items):
        if item.seq != seq or item.mission_type is not mission_type:
            return MissionRefusal(MissionResult.INVALID_SEQUENCE, f"item {seq} out of place", seq)
        refusal = None if seq < first_checked else check_item(item, len(items))
        if refusal is not None:
            return refusal
    if mission_type is MissionType.FENCE:
        return _check_polygons(items)
    return None


def _check_polygons(items: list[MissionItem]) -> MissionRefusal | None:
    """Each polygon is a run of vertices of one kind, as long as its vertex count says."""
    i = 0
    while i < len(items):
        item = items[i]
        if item.command not in POLYGON_COMMANDS:
            i += 1
            continue
        n = int(item.params[0])
        run = items[i : i + n]
        if len(run) < n or any(v.command != item.command or int(v.params[0]) != n for v in run):
            return _bad(item, 1, f"polygon of {n} vertices is not {n} items of one kind")
        i += n
    return None


class MissionStore:
    """The three stored lists; each is replaced whole (an upload) or cleared, never edited."""

    def __init__(self) -> None:
        self._items: dict[MissionType, tuple[MissionItem, ...]] = dict.fromkeys(MissionType, ())
        self.version = 0  # counts changes, so the autopilot rebuilds fences and plans cheaply

    def items(self, mission_type: MissionType) -> tuple[MissionItem, ...]:
        """Return the stored items of one type, in sequence order."""
        return self._items[mission_type]

    def replace(
        self, mission_type: MissionType, items: list[MissionItem], first_checked: int = 0
    ) -> MissionRefusal | None:
        """Store a checked plan in place of the old one; on a refusal nothing changes."""
        refusal = check_plan(mission_type, items, first_checked)
        if refusal is None:
            self._items[mission_type] = tuple(items)
            self.version += 1
        return refusal

    def clear(self, mission_type: MissionType | None = None) -> None:
        """Forget one type's items, or all of them (None)."""
        for kind in MissionType if mission_type is None else (mission_type,):
            self._items[kind] = ()
        self.version += 1
