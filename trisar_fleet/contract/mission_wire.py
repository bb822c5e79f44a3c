"""One MISSION_ITEM(_INT) as plain fields: what both ends of the mission protocol put on the wire.

The vehicle decodes uploads from it and answers downloads with it; the ground station builds its
uploads and reads downloads into it. `scaled` says x and y are degrees * 1e7 integers in global
frames (MISSION_ITEM_INT) rather than float degrees (the legacy MISSION_ITEM, which DroneKit
and older scripts still send). Pure: reads a pymavlink message by attribute, imports none.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any


@dataclass(frozen=True, slots=True)
class WireItem:
    """The payload of one MISSION_ITEM(_INT), less its addressing."""

    seq: int
    frame: int
    command: int
    current: int
    autocontinue: int
    params: tuple[float, float, float, float]
    x: float
    y: float
    z: float
    mission_type: int
    scaled: bool = True


def wire_item_of(msg: Any) -> WireItem:
    """Read a received MISSION_ITEM_INT, or a legacy MISSION_ITEM, as it came."""
    return WireItem(
        seq=msg.seq,
        frame=msg.frame,
        command=msg.command,
        current=msg.current,
        autocontinue=msg.autocontinue,
        params=(msg.param1, msg.param2, msg.param3, msg.param4),
        x=msg.x,
        y=msg.y,
        z=msg.z,
        mission_type=msg.mission_type,
        scaled=msg.get_type() == "MISSION_ITEM_INT",
    )


def item_int_fields(item: WireItem) -> tuple[Any, ...]:
    """Return mission_item_int_send's arguments after the target: seq through mission_type."""
    if not item.scaled:
        raise ValueError(f"item {item.seq}: float degrees cannot go out as MISSION_ITEM_INT")
    return (
        item.seq,
        item.frame,
        item.command,
        item.current,
        item.autocontinue,
        *item.params,
        int(item.x),
        int(item.y),
        item.z,
        item.mission_type,
    )
