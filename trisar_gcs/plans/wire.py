"""Plan items <-> the fields of MISSION_ITEM_INT, per autopilot convention.

Degrees become degE7 integers in global frames (MAV_FRAME_MISSION and local frames carry x and y
as they are). ArduPilot keeps home at seq 0 of the mission list, so its upload starts with a home
item and its download's seq 0 is home; PX4 keeps no home item, so mission seq k there is plan
seq k + 1, and DO_JUMP targets (param1, home = 0 in plans) shift by one on the way. Fence and
rally lists start at seq 0 everywhere. Pure: no pymavlink.
"""

from __future__ import annotations

import dataclasses
import math

from trisar_fleet.contract.mission_wire import WireItem
from trisar_gcs.plans.items import (
    CMD_DO_JUMP,
    CMD_NAV_WAYPOINT,
    FRAME_GLOBAL,
    GLOBAL_FRAMES,
    HomePosition,
    MissionType,
    PlanItem,
)

DEG_E7 = 1e7


def _scaled(value: float, frame: int) -> int:
    if not math.isfinite(value):
        return 0
    return round(value * DEG_E7) if frame in GLOBAL_FRAMES else round(value)


def to_wire(
    items: tuple[PlanItem, ...],
    kind: MissionType,
    home_at_seq0: bool,
    home: HomePosition | None = None,
) -> list[WireItem]:
    """Number a plan's list for upload; a mission with home_at_seq0 gets a home item first."""
    listed = list(items)
    jump_shift = 0
    if kind is MissionType.MISSION:
        if home_at_seq0:
            h = home or HomePosition(0.0, 0.0, 0.0)
            listed.insert(
                0, PlanItem(CMD_NAV_WAYPOINT, FRAME_GLOBAL, x=h.lat_deg, y=h.lon_deg, z=h.alt_m)
            )
        else:
            jump_shift = -1
    wire = []
    for seq, item in enumerate(listed):
        param1 = item.param1 + jump_shift if item.command == CMD_DO_JUMP else item.param1
        wire.append(
            WireItem(
                seq=seq,
                frame=item.frame,
                command=item.command,
                current=int(seq == 0),
                autocontinue=int(item.autocontinue),
                params=(param1, item.param2, item.param3, item.param4),
                x=_scaled(item.x, item.frame),
                y=_scaled(item.y, item.frame),
                z=item.z,
                mission_type=kind.value,
            )
        )
    return wire


def from_wire(
    wire: list[WireItem], kind: MissionType, home_at_seq0: bool
) -> tuple[tuple[PlanItem, ...], HomePosition | None]:
    """Return a downloaded list as plan items, and home where the vehicle keeps it at seq 0."""
    items = []
    for w in wire:
        scale = DEG_E7 if w.scaled and w.frame in GLOBAL_FRAMES else 1.0
        item = PlanItem(
            w.command,
            w.frame,
            *w.params,
            x=w.x / scale,
            y=w.y / scale,
            z=w.z,
            autocontinue=bool(w.autocontinue),
        )
        items.append(item)
    home = None
    if kind is MissionType.MISSION:
        if home_at_seq0 and items:
            first = items.pop(0)
            home = HomePosition(first.x, first.y, first.z)
        elif not home_at_seq0:
            items = [
                dataclasses.replace(i, param1=i.param1 + 1) if i.command == CMD_DO_JUMP else i
                for i in items
            ]
    return tuple(items), home
