"""The `QGC WPL 110` text format: what MAVProxy's `wp save`, `fence save` and `rally save` write.

One header line, then one tab-separated line per item: seq, current, frame, command, param1..4,
x/latitude, y/longitude, z/altitude, autocontinue (mavlink.io "File Formats"). Lines starting
with `#` are comments. A mission file's item 0 is home (ArduPilot keeps home at seq 0, and
QGroundControl reads the first line as the planned home for every autopilot); fence and rally
files have no home line. pymavlink's own `mavwp` reads what this module writes and the other way
round (a unit test checks both). Pure: text in, text out.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Callable
from typing import TypeVar

from trisar_gcs.errors import ScenarioError
from trisar_gcs.plans.items import (
    CMD_NAV_WAYPOINT,
    FENCE_COMMANDS,
    FRAME_GLOBAL,
    RALLY_COMMANDS,
    HomePosition,
    MissionType,
    Plan,
    PlanItem,
    item_problem,
    jump_problem,
)

HEADER = "QGC WPL 110"
FIELDS = (
    "seq",
    "current",
    "frame",
    "command",
    "param1",
    "param2",
    "param3",
    "param4",
    "x/latitude",
    "y/longitude",
    "z/altitude",
    "autocontinue",
)
T = TypeVar("T", int, float)


def is_wpl(text: str) -> bool:
    """Tell whether a text starts with a QGC WPL header (of any version)."""
    return text.lstrip("\ufeff").startswith("QGC WPL")


def infer_kind(text: str) -> MissionType:
    """Guess a WPL file's mission type from its commands (fence and rally have their own)."""
    commands = set()
    for line in text.splitlines()[1:]:
        cells = line.split()
        if len(cells) == len(FIELDS) and not line.startswith("#") and cells[3].isdigit():
            commands.add(int(cells[3]))
    if commands and commands <= FENCE_COMMANDS:
        return MissionType.FENCE
    if commands and commands <= RALLY_COMMANDS:
        return MissionType.RALLY
    return MissionType.MISSION


def read_wpl(text: str, path: str, kind: MissionType) -> Plan:
    """Parse a QGC WPL 110 text into a Plan holding its items under `kind`.

    Raises ScenarioError naming the file, the line and the field of the first fault.
    """
    lines = text.lstrip("\ufeff").splitlines()
    if not lines or lines[0].strip() != HEADER:
        first = lines[0].strip() if lines else ""
        raise ScenarioError(path, "header", f"{first!r} is not {HEADER!r}", 1)
    items: list[PlanItem] = []
    item_lines: list[int] = []
    for number, line in enumerate(lines[1:], start=2):
        if not line.strip() or line.lstrip().startswith("#"):
            continue
        item = _parse_line(line, path, number, len(items), kind)
        items.append(item)
        item_lines.append(number)
    home: HomePosition | None = None
    if kind is MissionType.MISSION:
        if not items:
            raise ScenarioError(path, "seq 0", "a mission file needs its home line (seq 0)", 1)
        first = items.pop(0)
        item_lines.pop(0)
        home = HomePosition(first.x, first.y, first.z)
    jump = jump_problem(tuple(items))
    if jump is not None:
        raise ScenarioError(path, "param1", jump[1], item_lines[jump[0]])
    if kind is MissionType.MISSION:
        return Plan(mission=tuple(items), home=home)
    return Plan(fence=tuple(items)) if kind is MissionType.FENCE else Plan(rally=tuple(items))


def _parse_line(line: str, path: str, number: int, seq: int, kind: MissionType) -> PlanItem:
    cells = line.split()
    if len(cells) != len(FIELDS):
        raise ScenarioError(
            path, "line", f"{len(cells)} values where {len(FIELDS)} are needed", number
        )

    def cell(i: int, parse: Callable[[str], T]) -> T:
        try:
            return parse(cells[i])
        except ValueError:
            kind_name = "an integer" if parse is int else "a number"
            raise ScenarioError(
                path, FIELDS[i], f"{cells[i]!r} is not {kind_name}", number
            ) from None

    got_seq = cell(0, int)
    if got_seq != seq:
        raise ScenarioError(
            path, "seq", f"{got_seq} where {seq} was expected (items count 0, 1, 2, ...)", number
        )
    item = PlanItem(
        command=cell(3, int),
        frame=cell(2, int),
        param1=cell(4, float),
        param2=cell(5, float),
        param3=cell(6, float),
        param4=cell(7, float),
        x=cell(8, float),
        y=cell(9, float),
        z=cell(10, float),
        autocontinue=_flag(cell(11, int), "autocontinue", path, number),
        current=_flag(cell(1, int), "current", path, number),
    )
    home_line = kind is MissionType.MISSION and seq == 0
    if home_line and item.command == 0:  # Mission Planner writes home as command 0
        item = dataclasses.replace(item, command=CMD_NAV_WAYPOINT)
    problem = item_problem(item, kind)
    if problem is not None:
        raise ScenarioError(path, problem[0], problem[1], number)
    return item


def _flag(value: int, name: str, path: str, number: int) -> bool:
    if value not in (0, 1):
        raise ScenarioError(path, name, f"{value} is not 0 or 1", number)
    return bool(value)


def write_wpl(plan: Plan, kind: MissionType) -> str:
    """Return the QGC WPL 110 text of one of a plan's item lists (a mission gets its home line).

    A mission without a planned home gets a home line of zeros, as ArduPilot overwrites its
    seq 0 with the real home on upload anyway.
    """
    rows = [HEADER]
    items = list(plan.items(kind))
    if kind is MissionType.MISSION:
        home = plan.home or HomePosition(0.0, 0.0, 0.0)
        items.insert(
            0,
            PlanItem(
                CMD_NAV_WAYPOINT,
                FRAME_GLOBAL,
                x=home.lat_deg,
                y=home.lon_deg,
                z=home.alt_m,
                current=True,
            ),
        )
    for seq, item in enumerate(items):
        cells = [
            str(seq),
            str(int(item.current)),
            str(item.frame),
            str(item.command),
            *(_number(p, 8) for p in (item.param1, item.param2, item.param3, item.param4)),
            _number(item.x, 8),
            _number(item.y, 8),
            _number(item.z, 6),
            str(int(item.autocontinue)),
        ]
        rows.append("\t".join(cells))
    return "\n".join(rows) + "\n"


def _number(value: float, decimals: int) -> str:
    return "nan" if math.isnan(value) else f"{value:.{decimals}f}"
