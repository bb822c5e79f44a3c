"""The mission protocol from the ground side, written the pymavlink way, for tests.

`upload` answers the vehicle's MISSION_REQUEST_INT / MISSION_REQUEST with MISSION_ITEM_INT until
its MISSION_ACK; `download` walks MISSION_REQUEST_LIST -> MISSION_COUNT -> MISSION_REQUEST_INT.
`send_raw` lets a test send whatever it likes (gaps, duplicates, bad values).
"""

from __future__ import annotations

from dataclasses import dataclass

from pymavlink.dialects.v20 import ardupilotmega as mavlink2

from tests.integration.pymavlink_gcs import Message, PymavlinkGcs

NAN = float("nan")
REL = mavlink2.MAV_FRAME_GLOBAL_RELATIVE_ALT_INT


@dataclass(frozen=True)
class Item:
    """One MISSION_ITEM_INT's fields (x, y: degrees * 1e7)."""

    command: int
    x: int = 0
    y: int = 0
    z: float = 0.0
    frame: int = REL
    params: tuple[float, float, float, float] = (0.0, 0.0, 0.0, NAN)
    mission_type: int = 0


def waypoint(lat: float, lon: float, alt: float, hold_s: float = 0.0) -> Item:
    """A NAV_WAYPOINT at (lat, lon) degrees, alt above home."""
    return Item(16, round(lat * 1e7), round(lon * 1e7), alt, params=(hold_s, 0.0, 0.0, NAN))


def send_item(gcs: PymavlinkGcs, seq: int, item: Item, current: int = 0) -> None:
    """Send one MISSION_ITEM_INT."""
    gcs.mav.mission_item_int_send(
        gcs.conn.target_system,
        gcs.conn.target_component,
        seq,
        item.frame,
        item.command,
        current,
        1,
        *item.params,
        item.x,
        item.y,
        item.z,
        item.mission_type,
    )


def _requests(gcs: PymavlinkGcs, start: int) -> list[Message]:
    return [
        m for m in gcs.seen[start:] if m.get_type() in ("MISSION_REQUEST_INT", "MISSION_REQUEST")
    ]


def upload(gcs: PymavlinkGcs, items: list[Item], mission_type: int = 0, timeout_s: float = 20.0):
    """Upload items; return the vehicle's MISSION_ACK."""
    start = len(gcs.seen)
    gcs.mav.mission_count_send(
        gcs.conn.target_system, gcs.conn.target_component, len(items), mission_type
    )
    answered: set[int] = set()

    def acked() -> bool:
        for req in _requests(gcs, start):
            if id(req) not in answered:
                answered.add(id(req))
                send_item(gcs, req.seq, items[req.seq])
        return any(
            m.get_type() == "MISSION_ACK" and m.mission_type == mission_type
            for m in gcs.seen[start:]
        )

    gcs.wait("MISSION_ACK", acked, timeout_s)
    return next(m for m in gcs.seen[start:] if m.get_type() == "MISSION_ACK")


def download(gcs: PymavlinkGcs, mission_type: int = 0, timeout_s: float = 10.0) -> list[Message]:
    """Download one list; return its MISSION_ITEM_INTs in order."""
    since = len(gcs.seen)
    gcs.mav.mission_request_list_send(
        gcs.conn.target_system, gcs.conn.target_component, mission_type
    )
    count = gcs.wait_msg(
        "MISSION_COUNT", lambda m: m.mission_type == mission_type, timeout_s, since
    ).count
    out = []
    for seq in range(count):
        since = len(gcs.seen)
        gcs.mav.mission_request_int_send(
            gcs.conn.target_system, gcs.conn.target_component, seq, mission_type
        )
        out.append(gcs.wait_msg("MISSION_ITEM_INT", lambda m, s=seq: m.seq == s, timeout_s, since))
    gcs.mav.mission_ack_send(gcs.conn.target_system, gcs.conn.target_component, 0, mission_type)
    return out


def fields(items: list[Message]) -> list[tuple]:
    """Return what identifies each downloaded item (for round-trip comparisons)."""
    return [(m.seq, m.frame, m.command, m.x, m.y, round(m.z, 3)) for m in items]
