"""QGroundControl `.plan` files (JSON): mission items, geofence polygons and circles, rally points.

The layout is QGroundControl's "Plan File Format" (file version 1, mission and rally version 2,
geoFence version 2): mission `SimpleItem`s carry command, frame, seven params (null = NaN) and
autoContinue; a `ComplexItem` (survey, corridor scan) is read through the simple items QGC stores
precomputed in `TransectStyleComplexItem.Items`. A DO_JUMP's param1 names its target's `doJumpId`
in the file and becomes the target's sequence number (home = 0) here. Errors name the file, the
line where the offending JSON object starts and the field's path (`mission.items[2].params[4]`).
Pure: text in, text out.
"""

from __future__ import annotations

import bisect
import dataclasses
import json
import json.decoder
import json.scanner
import math
from typing import Any

from trisar_gcs.errors import ScenarioError
from trisar_gcs.plans.items import (
    CMD_DO_JUMP,
    CMD_NAV_FENCE_CIRCLE_EXCLUSION,
    CMD_NAV_FENCE_CIRCLE_INCLUSION,
    CMD_NAV_FENCE_POLYGON_VERTEX_EXCLUSION,
    CMD_NAV_FENCE_POLYGON_VERTEX_INCLUSION,
    CMD_NAV_FENCE_RETURN_POINT,
    CMD_NAV_RALLY_POINT,
    FENCE_CIRCLE_COMMANDS,
    FENCE_POLYGON_COMMANDS,
    FRAME_GLOBAL,
    FRAME_GLOBAL_RELATIVE_ALT,
    HomePosition,
    MissionType,
    Plan,
    PlanItem,
    item_problem,
    jump_problem,
)

FILE_VERSION = 1
MISSION_VERSION = 2
FENCE_VERSION = 2
RALLY_VERSION = 2
MAV_TYPE_QUADROTOR = 2


class _Located(dict):  # type: ignore[type-arg]
    """A JSON object that remembers the line its opening brace stands on."""

    line: int = 0


def _decode(text: str, path: str) -> Any:
    starts = [0] + [i + 1 for i, c in enumerate(text) if c == "\n"]
    decoder = json.JSONDecoder()

    def parse_object(s_and_end: tuple[str, int], *args: Any) -> tuple[_Located, int]:
        obj, end = json.decoder.JSONObject(s_and_end, *args)
        located = _Located(obj)
        located.line = bisect.bisect_right(starts, s_and_end[1] - 1)
        return located, end

    decoder.parse_object = parse_object  # type: ignore[attr-defined]
    decoder.scan_once = json.scanner.py_make_scanner(decoder)  # type: ignore[attr-defined]
    try:
        return decoder.decode(text)
    except json.JSONDecodeError as exc:
        raise ScenarioError(path, "json", f"{exc.msg} (column {exc.colno})", exc.lineno) from None


class _Reader:
    """Typed access to the decoded document, raising ScenarioError with path and line."""

    def __init__(self, path: str) -> None:
        self.path = path

    def fail(self, where: str, message: str, obj: Any) -> ScenarioError:
        return ScenarioError(self.path, where, message, getattr(obj, "line", None))

    def obj(self, parent: Any, key: str, where: str, required: bool = True) -> _Located | None:
        value = parent.get(key)
        if value is None and not required:
            return None
        if not isinstance(value, dict):
            raise self.fail(f"{where}{key}", "missing or not a JSON object", parent)
        return value  # type: ignore[return-value]

    def list(self, parent: Any, key: str, where: str, required: bool = False) -> list[Any]:
        value = parent.get(key, None if required else [])
        if not isinstance(value, list):
            raise self.fail(f"{where}{key}", "missing or not a JSON array", parent)
        return value

    def number(self, value: Any, where: str, owner: Any, nullable: bool = False) -> float:
        if value is None and nullable:
            return math.nan
        if isinstance(value, bool) or not isinstance(value, int | float):
            raise self.fail(where, f"{value!r} is not a number", owner)
        return float(value)

    def integer(self, parent: Any, key: str, where: str) -> int:
        value = parent.get(key)
        if isinstance(value, bool) or not isinstance(value, int):
            raise self.fail(f"{where}{key}", f"{value!r} is not an integer", parent)
        return value

    def version(self, parent: Any, where: str, expected: int) -> None:
        got = parent.get("version")
        if got != expected:
            raise self.fail(f"{where}version", f"{got!r} is not {expected}", parent)

    def coordinate(self, value: Any, where: str, owner: Any, size: int) -> list[float]:
        if not isinstance(value, list) or len(value) != size:
            raise self.fail(
                where, f"{value!r} is not [{', '.join(['lat', 'lon', 'alt'][:size])}]", owner
            )
        return [self.number(v, f"{where}[{i}]", owner) for i, v in enumerate(value)]


def read_plan(text: str, path: str) -> Plan:
    """Parse a QGroundControl .plan document; raise ScenarioError at its first fault."""
    doc = _decode(text, path)
    r = _Reader(path)
    if not isinstance(doc, dict) or doc.get("fileType") != "Plan":
        raise r.fail("fileType", 'not a QGroundControl plan (fileType must be "Plan")', doc)
    r.version(doc, "", FILE_VERSION)
    mission = r.obj(doc, "mission", "")
    assert mission is not None
    r.version(mission, "mission.", MISSION_VERSION)
    home = None
    if mission.get("plannedHomePosition") is not None:
        lat, lon, alt = r.coordinate(
            mission["plannedHomePosition"], "mission.plannedHomePosition", mission, 3
        )
        home = HomePosition(lat, lon, alt)
    cruise = mission.get("cruiseSpeed")
    items = _mission_items(r, mission)
    fence = _fence_items(r, r.obj(doc, "geoFence", "", required=False))
    rally = _rally_items(r, r.obj(doc, "rallyPoints", "", required=False))
    return Plan(
        mission=items,
        fence=fence,
        rally=rally,
        home=home,
        cruise_speed_m_s=float(cruise) if isinstance(cruise, int | float) else None,
    )


def _mission_items(r: _Reader, mission: _Located) -> tuple[PlanItem, ...]:
    entries: list[tuple[str, _Located]] = []
    for i, entry in enumerate(r.list(mission, "items", "mission.", required=True)):
        where = f"mission.items[{i}]"
        if not isinstance(entry, dict):
            raise r.fail(where, "is not a JSON object", mission)
        kind = entry.get("type")
        if kind == "SimpleItem":
            entries.append((where, entry))  # type: ignore[arg-type]
        elif kind == "ComplexItem":
            transect = entry.get("TransectStyleComplexItem")
            sub = transect.get("Items") if isinstance(transect, dict) else None
            if not isinstance(sub, list):
                raise r.fail(
                    f"{where}.complexItemType",
                    f"{entry.get('complexItemType')!r} has no precomputed "
                    "TransectStyleComplexItem.Items to fly (save it again in QGroundControl)",
                    entry,
                )
            entries.extend(
                (f"{where}.TransectStyleComplexItem.Items[{j}]", s) for j, s in enumerate(sub)
            )
        else:
            raise r.fail(f"{where}.type", f"{kind!r} is not SimpleItem or ComplexItem", entry)
    items = [_simple_item(r, where, entry) for where, entry in entries]
    seq_of_jump_id = {}
    for seq, (_, entry) in enumerate(entries, start=1):
        jump_id = entry.get("doJumpId") if isinstance(entry, dict) else None
        seq_of_jump_id.setdefault(jump_id if isinstance(jump_id, int) else seq, seq)
    for i, item in enumerate(items):
        if item.command == CMD_DO_JUMP and item.param1 in seq_of_jump_id:
            items[i] = dataclasses.replace(item, param1=float(seq_of_jump_id[int(item.param1)]))
    jump = jump_problem(tuple(items))
    if jump is not None:
        where, entry = entries[jump[0]]
        raise r.fail(f"{where}.params[0]", jump[1], entry)
    return tuple(items)


def _simple_item(r: _Reader, where: str, entry: Any) -> PlanItem:
    if not isinstance(entry, dict):
        raise r.fail(where, "is not a JSON object", entry)
    params = entry.get("params")
    if not isinstance(params, list) or len(params) != 7:
        raise r.fail(f"{where}.params", f"{params!r} is not a list of 7 params", entry)
    p = [r.number(v, f"{where}.params[{k}]", entry, nullable=True) for k, v in enumerate(params)]
    auto = entry.get("autoContinue", True)
    if not isinstance(auto, bool):
        raise r.fail(f"{where}.autoContinue", f"{auto!r} is not true or false", entry)
    item = PlanItem(
        command=r.integer(entry, "command", f"{where}."),
        frame=r.integer(entry, "frame", f"{where}."),
        param1=p[0],
        param2=p[1],
        param3=p[2],
        param4=p[3],
        x=0.0 if math.isnan(p[4]) else p[4],
        y=0.0 if math.isnan(p[5]) else p[5],
        z=p[6],
        autocontinue=auto,
    )
    _check(r, item, MissionType.MISSION, where, entry)
    return item


def _check(r: _Reader, item: PlanItem, kind: MissionType, where: str, owner: Any) -> None:
    problem = item_problem(item, kind)
    if problem is not None:
        raise r.fail(f"{where}.{problem[0]}", problem[1], owner)


def _fence_items(r: _Reader, fence: _Located | None) -> tuple[PlanItem, ...]:
    if fence is None:
        return ()
    r.version(fence, "geoFence.", FENCE_VERSION)
    items: list[PlanItem] = []
    for i, poly in enumerate(r.list(fence, "polygons", "geoFence.")):
        where = f"geoFence.polygons[{i}]"
        if not isinstance(poly, dict):
            raise r.fail(where, "is not a JSON object", fence)
        vertices = r.list(poly, "polygon", f"{where}.", required=True)
        command = (
            CMD_NAV_FENCE_POLYGON_VERTEX_INCLUSION
            if poly.get("inclusion", True)
            else CMD_NAV_FENCE_POLYGON_VERTEX_EXCLUSION
        )
        for j, vertex in enumerate(vertices):
            lat, lon = r.coordinate(vertex, f"{where}.polygon[{j}]", poly, 2)
            item = PlanItem(command, FRAME_GLOBAL, param1=float(len(vertices)), x=lat, y=lon)
            _check(r, item, MissionType.FENCE, f"{where}.polygon[{j}]", poly)
            items.append(item)
    for i, circle in enumerate(r.list(fence, "circles", "geoFence.")):
        where = f"geoFence.circles[{i}]"
        if not isinstance(circle, dict):
            raise r.fail(where, "is not a JSON object", fence)
        body = r.obj(circle, "circle", f"{where}.")
        lat, lon = r.coordinate(body.get("center"), f"{where}.circle.center", body, 2)  # type: ignore[union-attr]
        radius = r.number(body.get("radius"), f"{where}.circle.radius", body)  # type: ignore[union-attr]
        command = (
            CMD_NAV_FENCE_CIRCLE_INCLUSION
            if circle.get("inclusion", True)
            else CMD_NAV_FENCE_CIRCLE_EXCLUSION
        )
        item = PlanItem(command, FRAME_GLOBAL, param1=radius, x=lat, y=lon)
        _check(r, item, MissionType.FENCE, where, circle)
        items.append(item)
    if fence.get("breachReturn") is not None:
        lat, lon, alt = r.coordinate(fence["breachReturn"], "geoFence.breachReturn", fence, 3)
        items.append(
            PlanItem(CMD_NAV_FENCE_RETURN_POINT, FRAME_GLOBAL_RELATIVE_ALT, x=lat, y=lon, z=alt)
        )
    return tuple(items)


def _rally_items(r: _Reader, rally: _Located | None) -> tuple[PlanItem, ...]:
    if rally is None:
        return ()
    r.version(rally, "rallyPoints.", RALLY_VERSION)
    items = []
    for i, point in enumerate(r.list(rally, "points", "rallyPoints.")):
        lat, lon, alt = r.coordinate(point, f"rallyPoints.points[{i}]", rally, 3)
        item = PlanItem(CMD_NAV_RALLY_POINT, FRAME_GLOBAL_RELATIVE_ALT, x=lat, y=lon, z=alt)
        _check(r, item, MissionType.RALLY, f"rallyPoints.points[{i}]", rally)
        items.append(item)
    return tuple(items)


def _json_number(value: float) -> float | None:
    return None if math.isnan(value) else value


def write_plan(plan: Plan, firmware_type: int = 0) -> str:
    """Return the .plan JSON of a plan (firmware_type is MAV_AUTOPILOT; 0 = generic)."""
    items = []
    for seq, item in enumerate(plan.mission, start=1):
        items.append(
            {
                "autoContinue": item.autocontinue,
                "command": item.command,
                "doJumpId": seq,
                "frame": item.frame,
                "params": [_json_number(p) for p in item.params],
                "type": "SimpleItem",
            }
        )
    mission: dict[str, Any] = {
        "cruiseSpeed": plan.cruise_speed_m_s or 15,
        "firmwareType": firmware_type,
        "hoverSpeed": plan.cruise_speed_m_s or 5,
        "items": items,
        "vehicleType": MAV_TYPE_QUADROTOR,
        "version": MISSION_VERSION,
    }
    if plan.home is not None:
        mission["plannedHomePosition"] = [plan.home.lat_deg, plan.home.lon_deg, plan.home.alt_m]
    doc = {
        "fileType": "Plan",
        "geoFence": _fence_json(plan.fence),
        "groundStation": "TriSAR",
        "mission": mission,
        "rallyPoints": {
            "points": [[p.x, p.y, p.z] for p in plan.rally],
            "version": RALLY_VERSION,
        },
        "version": FILE_VERSION,
    }
    return json.dumps(doc, indent=4) + "\n"


def _fence_json(fence: tuple[PlanItem, ...]) -> dict[str, Any]:
    polygons: list[dict[str, Any]] = []
    circles: list[dict[str, Any]] = []
    out: dict[str, Any] = {"circles": circles, "polygons": polygons, "version": FENCE_VERSION}
    i = 0
    while i < len(fence):
        item = fence[i]
        if item.command in FENCE_POLYGON_COMMANDS:
            count = max(int(item.param1), 1)
            vertices = fence[i : i + count]
            polygons.append(
                {
                    "inclusion": item.command == CMD_NAV_FENCE_POLYGON_VERTEX_INCLUSION,
                    "polygon": [[v.x, v.y] for v in vertices],
                    "version": 1,
                }
            )
            i += count
            continue
        if item.command in FENCE_CIRCLE_COMMANDS:
            circles.append(
                {
                    "circle": {"center": [item.x, item.y], "radius": item.param1},
                    "inclusion": item.command == CMD_NAV_FENCE_CIRCLE_INCLUSION,
                    "version": 1,
                }
            )
        elif item.command == CMD_NAV_FENCE_RETURN_POINT:
            out["breachReturn"] = [item.x, item.y, item.z]
        i += 1
    return out
