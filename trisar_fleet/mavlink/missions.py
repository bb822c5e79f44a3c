"""The mission microservice (mavlink.io "Mission Protocol") for mission, fence and rally lists.

Upload: MISSION_COUNT -> the vehicle requests each item, re-requesting on its own after
REQUEST_RETRY_S and giving up (MISSION_ACK OPERATION_CANCELLED) after REQUEST_RETRIES silent
tries -> MISSION_ACK with the vehicle's verdict on the whole plan. Download: MISSION_REQUEST_LIST
-> MISSION_COUNT, then each MISSION_REQUEST_INT (or legacy MISSION_REQUEST, answered with
MISSION_ITEM_INT all the same) -> the item. MISSION_CLEAR_ALL, MISSION_SET_CURRENT. An item whose
seq is not the one requested answers INVALID_SEQUENCE and the transfer goes on (a repeat of the
item just taken is a late duplicate and is ignored); any refused item or plan ends the upload
and leaves the stored list exactly as it was.

Requests: clients differ in what they answer. MAVSDK answers only MISSION_REQUEST_INT (and nacks
MISSION_REQUEST with UNSUPPORTED), DroneKit only MISSION_REQUEST (with either item kind). The
vehicle asks with MISSION_REQUEST_INT unless the client downloaded with MISSION_REQUEST before,
alternates the two while no item has come, then keeps asking the way that was answered; a nack
UNSUPPORTED of MISSION_REQUEST switches to _INT.

Timing is link time (time.monotonic, injected): a transfer is between two programs and must time
out in lockstep too, where sim time stands still while the ground station uploads.
"""

from __future__ import annotations

import dataclasses
import logging
import time
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Protocol

from pymavlink.dialects.v20 import ardupilotmega as mavlink2

from trisar_fleet.contract.frames import GeodeticOrigin
from trisar_fleet.contract.mission_wire import item_int_fields, wire_item_of
from trisar_fleet.mavlink.codec import LinkCounters, Message
from trisar_fleet.mavlink.mission_items import (
    decode_item,
    home_wire,
    mission_type_of,
    wire_of,
)
from trisar_fleet.vehicle.mission import (
    CAPACITY,
    MissionItem,
    MissionRefusal,
    MissionResult,
    MissionType,
)
from trisar_fleet.vehicle.types import CommandOutcome, Refused, VehicleState

logger = logging.getLogger(__name__)

REQUEST_RETRY_S = 0.5
REQUEST_RETRIES = 10
REFUSAL_TEXT_GAP_S = 0.5
"""Refusals are told (STATUSTEXT, log) at most this often; each still gets its MISSION_ACK, so a
flood of bad messages is answered without being amplified into a flood of text."""
MISSION_TYPE_ALL = 255
Partner = tuple[int, int]


class MissionVehicle(Protocol):
    """The part of the Vehicle the mission protocol drives."""

    def state(self) -> VehicleState: ...
    def mission_items(self, mission_type: MissionType) -> tuple[MissionItem, ...]: ...
    def mission_change_denied(self, mission_type: MissionType) -> str | None: ...
    def store_mission(
        self, mission_type: MissionType, items: list[MissionItem]
    ) -> MissionRefusal | None: ...
    def clear_mission(self, mission_type: MissionType | None) -> MissionRefusal | None: ...
    def set_mission_current(self, seq: int) -> CommandOutcome: ...


@dataclass(slots=True)
class Upload:
    """One upload in progress."""

    mission_type: MissionType
    count: int
    partner: Partner
    use_int: bool
    items: list[MissionItem] = field(default_factory=list)
    answered: bool = False  # an item came: keep to the request kind it answered
    next_try_s: float = 0.0
    tries: int = 0


class MissionServer:
    """Serves one vehicle's lists to every client; the endpoint feeds `on_*`, calls `service()`."""

    def __init__(
        self,
        vehicle: MissionVehicle,
        mav: mavlink2.MAVLink,
        send: Callable[[Message], None],
        *,
        origin: GeodeticOrigin,
        home_at_zero: bool,
        counters: LinkCounters,
        statustext: Callable[[str], None],
        clock: Callable[[], float] = time.monotonic,
    ) -> None:
        self._vehicle = vehicle
        self._mav = mav
        self._send = send
        self._origin = origin
        self._home_at_zero = home_at_zero
        self._counters = counters
        self._statustext = statustext
        self._clock = clock
        self.upload: Upload | None = None
        self._legacy: set[Partner] = set()
        self._next_text_s = -float("inf")
        self._untold = 0

    # ---- helpers -----------------------------------------------------------------------------

    def _ack(self, partner: Partner, kind: int, result: MissionResult, reason: str = "") -> None:
        self._send(self._mav.mission_ack_encode(partner[0], partner[1], int(result), kind))
        if result is not MissionResult.ACCEPTED:
            self.tell(f"Mission: {result.name}" + (f": {reason}" if reason else ""), partner)

    def tell(self, text: str, partner: Partner) -> None:
        """Say why something was refused (STATUSTEXT, log), at most every REFUSAL_TEXT_GAP_S."""
        now = self._clock()
        if now < self._next_text_s:
            self._untold += 1
            logger.debug("to %s: %s", partner, text)
            return
        more = f" (+{self._untold} more refused)" if self._untold else ""
        self._next_text_s, self._untold = now + REFUSAL_TEXT_GAP_S, 0
        self._statustext(text + more)
        logger.warning("to %s: %s%s", partner, text, more)

    def first_seq(self, mission_type: MissionType) -> int:
        """Return the first seq that is not home (1 for an ArduCopter mission, else 0)."""
        return 1 if self._home_at_zero and mission_type is MissionType.MISSION else 0

    def count(self, mission_type: MissionType) -> int:
        """Return how many items a download of this type has (home included for ArduCopter)."""
        n = len(self._vehicle.mission_items(mission_type))
        return max(n, 1) if self.first_seq(mission_type) else n

    def _request(self, up: Upload) -> None:
        seq, (sysid, compid), kind = len(up.items), up.partner, int(up.mission_type)
        if up.use_int:
            self._send(self._mav.mission_request_int_encode(sysid, compid, seq, kind))
        else:
            self._send(self._mav.mission_request_encode(sysid, compid, seq, kind))
        up.next_try_s = self._clock() + REQUEST_RETRY_S

    # ---- periodic ----------------------------------------------------------------------------

    def service(self) -> None:
        """Re-request a late item, or give the upload up after REQUEST_RETRIES silent tries."""
        up = self.upload
        if up is None or self._clock() < up.next_try_s:
            return
        up.tries += 1
        if up.tries > REQUEST_RETRIES:
            self.upload = None
            self._ack(
                up.partner,
                int(up.mission_type),
                MissionResult.OPERATION_CANCELLED,
                f"no item {len(up.items)} after {REQUEST_RETRIES} requests",
            )
            return
        if not up.answered:
            up.use_int = not up.use_int
        self._request(up)

    # ---- incoming ----------------------------------------------------------------------------

    def on_count(self, msg: Message) -> None:
        """MISSION_COUNT: start an upload (0 clears the list)."""
        partner = (msg.get_srcSystem(), msg.get_srcComponent())
        kind = mission_type_of(msg.mission_type)
        if kind is None:
            self._ack(partner, msg.mission_type, MissionResult.UNSUPPORTED, "mission type")
            return
        if self.upload is not None and self.upload.partner != partner:
            self._ack(partner, int(kind), MissionResult.DENIED, "another upload is in progress")
            return
        denied = self._vehicle.mission_change_denied(kind)
        if denied is not None:
            self.upload = None
            self._ack(partner, int(kind), MissionResult.DENIED, denied)
            return
        if msg.count > CAPACITY[kind]:
            self.upload = None
            self._ack(partner, int(kind), MissionResult.NO_SPACE, f"{msg.count} items")
            return
        if msg.count == 0:
            self.upload = None
            self._finish(partner, kind, self._vehicle.clear_mission(kind))
            return
        self.upload = Upload(kind, msg.count, partner, use_int=partner not in self._legacy)
        self._request(self.upload)

    def on_item(self, msg: Message) -> None:
        """MISSION_ITEM(_INT) of an upload (current = 2 / 3 goto is the endpoint's)."""
        partner = (msg.get_srcSystem(), msg.get_srcComponent())
        up = self.upload
        if up is None or up.partner != partner or msg.mission_type != up.mission_type:
            self._counters.unsupported += 1
            self._ack(partner, msg.mission_type, MissionResult.ERROR, "no upload of this type")
            return
        expected = len(up.items)
        if msg.seq == expected - 1:
            return  # the item just taken, sent again: a late duplicate
        if msg.seq != expected:
            self._ack(
                partner,
                int(up.mission_type),
                MissionResult.INVALID_SEQUENCE,
                f"item {msg.seq} while expecting {expected}",
            )
            return
        item = self._decode(msg)
        if isinstance(item, MissionRefusal):
            self.upload = None
            self._ack(partner, int(up.mission_type), item.result, item.reason)
            return
        up.items.append(item)
        up.answered = True  # keep asking the way just answered (DroneKit answers the legacy
        up.tries = 0  # request with MISSION_ITEM_INT: the item's kind says nothing of it)
        if len(up.items) < up.count:
            self._request(up)
            return
        self.upload = None
        verdict = self._vehicle.store_mission(up.mission_type, up.items)
        self._finish(partner, up.mission_type, verdict)

    def _decode(self, msg: Message) -> MissionItem | MissionRefusal:
        wire = wire_item_of(msg)
        item = decode_item(wire, self._origin)
        kind = mission_type_of(msg.mission_type)
        if isinstance(item, MissionRefusal) and kind and msg.seq < self.first_seq(kind):
            # ArduPilot's home slot: whatever comes is kept as sent and never flown
            zero = dataclasses.replace(
                wire, frame=0, current=0, autocontinue=1, x=0, y=0, z=0.0, scaled=True
            )
            item = decode_item(zero, self._origin)
        return item

    def _finish(self, partner: Partner, kind: MissionType, refusal: MissionRefusal | None) -> None:
        if refusal is None:
            self._ack(partner, int(kind), MissionResult.ACCEPTED)
            logger.info("%s of %d items stored", kind.name.lower(), self.count(kind))
        else:
            self._ack(partner, int(kind), refusal.result, refusal.reason)

    def on_ack(self, msg: Message) -> None:
        """A client's MISSION_ACK: ends a download, or cancels (or corrects) an upload."""
        up = self.upload
        partner = (msg.get_srcSystem(), msg.get_srcComponent())
        if up is None or up.partner != partner:
            return
        if msg.type == MissionResult.UNSUPPORTED and not up.use_int:
            up.use_int = True  # MAVSDK's way of asking for MISSION_REQUEST_INT
            self._request(up)
            return
        if msg.type != MissionResult.ACCEPTED:
            self.upload = None
            logger.info("upload cancelled by %s (%d)", partner, msg.type)

    def on_request_list(self, msg: Message) -> None:
        """MISSION_REQUEST_LIST: answer with the count of the list."""
        partner = (msg.get_srcSystem(), msg.get_srcComponent())
        kind = mission_type_of(msg.mission_type)
        if kind is None:
            self._ack(partner, msg.mission_type, MissionResult.UNSUPPORTED, "mission type")
            return
        self._send(self._mav.mission_count_encode(*partner, self.count(kind), int(kind)))

    def on_request(self, msg: Message, legacy: bool) -> None:
        """MISSION_REQUEST(_INT): send the item as MISSION_ITEM_INT."""
        partner = (msg.get_srcSystem(), msg.get_srcComponent())
        (self._legacy.add if legacy else self._legacy.discard)(partner)
        kind = mission_type_of(msg.mission_type)
        if kind is None:
            self._ack(partner, msg.mission_type, MissionResult.UNSUPPORTED, "mission type")
            return
        if not 0 <= msg.seq < self.count(kind):
            self._ack(
                partner,
                int(kind),
                MissionResult.INVALID_SEQUENCE,
                f"no item {msg.seq} of {self.count(kind)}",
            )
            return
        state = self._vehicle.state()
        if self.first_seq(kind) and msg.seq == 0:
            wire = home_wire(state.home_enu_m, self._origin, current=False)
        else:
            wire = wire_of(self._vehicle.mission_items(kind)[msg.seq], current=False)
        self._send(self._mav.mission_item_int_encode(*partner, *item_int_fields(wire)))

    def on_clear_all(self, msg: Message) -> None:
        """MISSION_CLEAR_ALL: clear one list (or all, type 255)."""
        partner = (msg.get_srcSystem(), msg.get_srcComponent())
        if msg.mission_type == MISSION_TYPE_ALL:
            self._finish(partner, MissionType.MISSION, self._vehicle.clear_mission(None))
            return
        kind = mission_type_of(msg.mission_type)
        if kind is None:
            self._ack(partner, msg.mission_type, MissionResult.UNSUPPORTED, "mission type")
            return
        self._finish(partner, kind, self._vehicle.clear_mission(kind))

    def on_set_current(self, msg: Message) -> bool:
        """MISSION_SET_CURRENT: jump; return whether it was taken (the endpoint reports)."""
        outcome = self._vehicle.set_mission_current(msg.seq)
        if isinstance(outcome, Refused):
            self.tell(outcome.reason, (msg.get_srcSystem(), msg.get_srcComponent()))
            return False
        return True
