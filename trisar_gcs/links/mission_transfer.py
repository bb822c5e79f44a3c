"""The ground side of the mavlink.io mission microservice, over one MavlinkLink.

Upload: MISSION_COUNT, then answer each MISSION_REQUEST_INT (or legacy MISSION_REQUEST) with its
MISSION_ITEM_INT until the vehicle's MISSION_ACK; the count is resent while no request comes,
and items are sent only when requested (the vehicle drives its own retries). Download:
MISSION_REQUEST_LIST, MISSION_COUNT, MISSION_REQUEST_INT per seq (resent on a timeout), a
MISSION_ITEM_INT (or legacy MISSION_ITEM) each, then our MISSION_ACK. Clear: MISSION_CLEAR_ALL,
MISSION_ACK. Every wait is bounded by `timeout_s` per step and `retries` resends; failures raise
MissionTimeout or MissionRejected naming the MAV_MISSION_RESULT. Together with `mavlink_link`
the only ground-side importer of pymavlink.
"""

from __future__ import annotations

import logging
import time
from collections import deque
from collections.abc import Iterator
from contextlib import contextmanager
from typing import Any

from pymavlink.dialects.v20 import common as mavlink2

from trisar_fleet.contract.mission_wire import WireItem, item_int_fields, wire_item_of
from trisar_gcs.errors import MissionRejected, MissionTimeout
from trisar_gcs.links.mavlink_link import AUTOPILOT_COMPONENT_ID, GCS_SYSTEM_ID, MavlinkLink
from trisar_gcs.plans.items import MissionType

logger = logging.getLogger(__name__)

DEFAULT_TIMEOUT_S = 1.5
DEFAULT_RETRIES = 5
MISSION_TYPE_ALL = mavlink2.MAV_MISSION_TYPE_ALL
_MISSION_IDS = frozenset(
    {
        mavlink2.MAVLINK_MSG_ID_MISSION_REQUEST_INT,
        mavlink2.MAVLINK_MSG_ID_MISSION_REQUEST,
        mavlink2.MAVLINK_MSG_ID_MISSION_ACK,
        mavlink2.MAVLINK_MSG_ID_MISSION_COUNT,
        mavlink2.MAVLINK_MSG_ID_MISSION_ITEM_INT,
        mavlink2.MAVLINK_MSG_ID_MISSION_ITEM,
    }
)
_RESULT_NAMES = {
    value: entry.name.removeprefix("MAV_MISSION_")
    for value, entry in mavlink2.enums["MAV_MISSION_RESULT"].items()
}


def result_name(result: int) -> str:
    """Return MAV_MISSION_RESULT's name without its prefix (INVALID_SEQUENCE, NO_SPACE, ...)."""
    return _RESULT_NAMES.get(result, str(result))


class MissionTransfer:
    """Upload, download and clear one vehicle's mission, fence or rally list; not thread-safe."""

    def __init__(
        self,
        link: MavlinkLink,
        *,
        timeout_s: float = DEFAULT_TIMEOUT_S,
        retries: int = DEFAULT_RETRIES,
    ) -> None:
        self.link = link
        self.timeout_s = timeout_s
        self.retries = retries
        self._inbox: deque[Any] = deque()
        self.resends = 0

    @contextmanager
    def _listening(self) -> Iterator[None]:
        self._inbox.clear()
        unsubscribe = self.link.subscribe(_MISSION_IDS, self._inbox.append)
        try:
            yield
        finally:
            unsubscribe()

    def _next(self, deadline_s: float) -> Any | None:
        """Return the next mission message addressed to us, or None at the deadline."""
        while True:
            while self._inbox:
                msg = self._inbox.popleft()
                if getattr(msg, "target_system", GCS_SYSTEM_ID) in (GCS_SYSTEM_ID, 0):
                    return msg
            left = deadline_s - time.monotonic()
            if left <= 0.0:
                return None
            self.link.keep_alive()
            self.link.poll(min(left, 0.05))

    def _sysid(self) -> int:
        return self.link._target()

    # -- upload ----------------------------------------------------------------------------

    def upload(self, kind: MissionType, items: list[WireItem]) -> None:
        """Store items as the vehicle's list of this kind; raise MissionRejected, MissionTimeout."""
        op = f"{kind.label} upload ({len(items)} items) to vehicle {self._sysid()}"
        mav = self.link.mav
        with self._listening():
            mav.mission_count_send(self._sysid(), AUTOPILOT_COMPONENT_ID, len(items), kind.value)
            requested: set[int] = set()
            misses = 0
            deadline = time.monotonic() + self.timeout_s
            while True:
                msg = self._next(deadline)
                if msg is None:
                    misses += 1
                    if misses > self.retries:
                        last = f"after item {max(requested)}" if requested else "to MISSION_COUNT"
                        raise MissionTimeout(f"{op}: no answer {last} in {misses} waits")
                    if not requested:  # the count itself may have been lost
                        self.resends += 1
                        mav.mission_count_send(
                            self._sysid(), AUTOPILOT_COMPONENT_ID, len(items), kind.value
                        )
                    deadline = time.monotonic() + self.timeout_s
                    continue
                if getattr(msg, "mission_type", 0) != kind.value:
                    continue
                name = msg.get_type()
                if name in ("MISSION_REQUEST_INT", "MISSION_REQUEST"):
                    if not 0 <= msg.seq < len(items):
                        logger.warning(
                            "%s: vehicle asked for seq %d of %d", op, msg.seq, len(items)
                        )
                        continue
                    self._send_item(items[msg.seq])
                    requested.add(msg.seq)
                    misses = 0
                    deadline = time.monotonic() + self.timeout_s
                elif name == "MISSION_ACK":
                    if msg.type != mavlink2.MAV_MISSION_ACCEPTED:
                        raise MissionRejected(op, result_name(msg.type))
                    if len(requested) == len(items):
                        return
                    logger.debug("%s: ACCEPTED before every item was asked for: stale", op)

    def _send_item(self, item: WireItem) -> None:
        self.link.mav.mission_item_int_send(
            self._sysid(), AUTOPILOT_COMPONENT_ID, *item_int_fields(item)
        )

    # -- download --------------------------------------------------------------------------

    def download(self, kind: MissionType) -> list[WireItem]:
        """Return the vehicle's list of this kind, seq 0 first."""
        op = f"{kind.label} download from vehicle {self._sysid()}"
        mav = self.link.mav
        target = (self._sysid(), AUTOPILOT_COMPONENT_ID)
        with self._listening():
            count_msg = self._exchange(
                op,
                "MISSION_COUNT",
                lambda: mav.mission_request_list_send(*target, kind.value),
                lambda m: True,
                kind,
            )
            items: list[WireItem] = []
            for seq in range(count_msg.count):
                msg = self._exchange(
                    op,
                    "MISSION_ITEM_INT",
                    lambda s=seq: mav.mission_request_int_send(*target, s, kind.value),
                    lambda m, s=seq: m.seq == s,
                    kind,
                )
                items.append(wire_item_of(msg))
            mav.mission_ack_send(*target, mavlink2.MAV_MISSION_ACCEPTED, kind.value)
        return items

    def _exchange(self, op: str, want: str, send: Any, match: Any, kind: MissionType) -> Any:
        """Send, then wait for the wanted message (resending on a timeout); raise on a NAK."""
        for attempt in range(self.retries + 1):
            if attempt:
                self.resends += 1
            send()
            deadline = time.monotonic() + self.timeout_s
            while (msg := self._next(deadline)) is not None:
                if getattr(msg, "mission_type", 0) != kind.value:
                    continue
                name = msg.get_type()
                if name == "MISSION_ACK" and msg.type != mavlink2.MAV_MISSION_ACCEPTED:
                    raise MissionRejected(op, result_name(msg.type))
                legacy = want == "MISSION_ITEM_INT" and name == "MISSION_ITEM"
                if (name == want or legacy) and match(msg):
                    return msg
        raise MissionTimeout(f"{op}: no {want} after {self.retries + 1} tries")

    # -- clear -----------------------------------------------------------------------------

    def clear(self, kind: MissionType | None = None) -> None:
        """Empty the vehicle's list of this kind (None: every kind, MAV_MISSION_TYPE_ALL)."""
        value = MISSION_TYPE_ALL if kind is None else kind.value
        label = "every list" if kind is None else kind.label
        op = f"{label} clear on vehicle {self._sysid()}"
        with self._listening():
            for attempt in range(self.retries + 1):
                if attempt:
                    self.resends += 1
                self.link.mav.mission_clear_all_send(self._sysid(), AUTOPILOT_COMPONENT_ID, value)
                deadline = time.monotonic() + self.timeout_s
                while (msg := self._next(deadline)) is not None:
                    if msg.get_type() != "MISSION_ACK" or msg.mission_type != value:
                        continue
                    if msg.type != mavlink2.MAV_MISSION_ACCEPTED:
                        raise MissionRejected(op, result_name(msg.type))
                    return
        raise MissionTimeout(f"{op}: no MISSION_ACK after {self.retries + 1} tries")
