"""The mission-protocol client's own error handling (resends, timeouts, refusals) against a tiny
scripted fake vehicle; flying real plans against real drones is in tests/integration."""

from __future__ import annotations

import dataclasses
import math
from typing import Any

import pytest
from pymavlink.dialects.v20 import common as mav

from tests.unit.gcs.test_links_mavlink import _link_with, port  # noqa: F401  (fixture)
from trisar_gcs.errors import MissionRejected, MissionTimeout
from trisar_gcs.links.mission_transfer import MissionTransfer
from trisar_gcs.plans import HomePosition, MissionType, PlanItem
from trisar_gcs.plans.items import CMD_DO_JUMP, CMD_NAV_WAYPOINT, FRAME_MISSION, GLOBAL_FRAMES
from trisar_gcs.plans.wire import from_wire, to_wire

ITEMS = (
    PlanItem(CMD_NAV_WAYPOINT, x=47.3977420, y=8.5455940, z=10.0),
    PlanItem(CMD_NAV_WAYPOINT, x=47.3981018, y=8.5455940, z=10.0, param4=math.nan),
    PlanItem(CMD_DO_JUMP, FRAME_MISSION, param1=1.0, param2=2.0),
)
HOME = HomePosition(47.0, 8.0, 488.0)


class FakeStore:
    """A vehicle's mission store speaking just enough of the protocol, with scripted faults."""

    def __init__(self, drop_first: str = "", nak: int | None = None, silent: bool = False) -> None:
        self.drop_first = drop_first
        self.nak = nak
        self.silent = silent
        self.stored: list[Any] = []
        self.incoming: list[Any] = []
        self.expected = 0

    def __call__(self, msg: Any) -> list[tuple[str, dict[str, Any]]]:
        name = msg.get_type()
        if self.silent or name == "HEARTBEAT":
            return []
        if name == self.drop_first:
            self.drop_first = ""
            return []
        addr = {"target_system": 255, "target_component": 190}
        if name == "MISSION_COUNT":
            if self.nak is not None:
                return [
                    ("mission_ack", {**addr, "type": self.nak, "mission_type": msg.mission_type})
                ]
            self.expected, self.incoming = msg.count, []
            return [("mission_request_int", {**addr, "seq": 0, "mission_type": msg.mission_type})]
        if name == "MISSION_ITEM_INT":
            self.incoming.append(msg)
            if len(self.incoming) < self.expected:
                seq = len(self.incoming)
                return [
                    ("mission_request_int", {**addr, "seq": seq, "mission_type": msg.mission_type})
                ]
            self.stored = self.incoming
            return [("mission_ack", {**addr, "type": 0, "mission_type": msg.mission_type})]
        if name == "MISSION_REQUEST_LIST":
            return [("mission_count", {**addr, "count": len(self.stored), "mission_type": 0})]
        if name == "MISSION_REQUEST_INT":
            s = self.stored[msg.seq]
            fields = {k: getattr(s, k) for k in s.get_fieldnames() if k not in addr}
            return [("mission_item_int", {**addr, **fields})]
        if name == "MISSION_CLEAR_ALL":
            self.stored = []
            return [("mission_ack", {**addr, "type": 0, "mission_type": msg.mission_type})]
        return []


def _round_trip(port: int, store: FakeStore) -> tuple[list[Any], MissionTransfer]:  # noqa: F811
    for link, _ in _link_with(port, store):
        transfer = MissionTransfer(link, timeout_s=0.3, retries=3)
        wire = to_wire(ITEMS, MissionType.MISSION, home_at_seq0=True, home=HOME)
        transfer.upload(MissionType.MISSION, wire)
        return transfer.download(MissionType.MISSION), transfer
    raise AssertionError("no link")


def test_upload_then_download_gives_the_items_back(port: int) -> None:  # noqa: F811
    got, transfer = _round_trip(port, FakeStore())
    items, home = from_wire(got, MissionType.MISSION, home_at_seq0=True)
    assert home == HOME
    assert [i.command for i in items] == [i.command for i in ITEMS]
    assert items[1].x == pytest.approx(ITEMS[1].x, abs=1e-7) and math.isnan(items[1].param4)
    assert items[2].param1 == 1.0 and transfer.resends == 0


@pytest.mark.parametrize("lost", ["MISSION_COUNT", "MISSION_REQUEST_LIST", "MISSION_REQUEST_INT"])
def test_a_lost_message_is_resent(port: int, lost: str) -> None:  # noqa: F811
    got, transfer = _round_trip(port, FakeStore(drop_first=lost))
    assert len(got) == 1 + len(ITEMS)
    assert transfer.resends == 1


def test_a_refusal_names_the_mission_result(port: int) -> None:  # noqa: F811
    for link, _ in _link_with(port, FakeStore(nak=mav.MAV_MISSION_NO_SPACE)):
        with pytest.raises(MissionRejected, match="NO_SPACE") as info:
            MissionTransfer(link, timeout_s=0.3).upload(MissionType.FENCE, [])
        assert info.value.result == "NO_SPACE"


@pytest.mark.parametrize("op", ["upload", "download", "clear"])
def test_a_silent_vehicle_is_a_timeout_after_the_retries(port: int, op: str) -> None:  # noqa: F811
    store = FakeStore(silent=True)
    for link, vehicle in _link_with(port, store):
        transfer = MissionTransfer(link, timeout_s=0.1, retries=2)
        with pytest.raises(MissionTimeout):
            if op == "upload":
                transfer.upload(MissionType.MISSION, to_wire(ITEMS, MissionType.MISSION, False))
            elif op == "download":
                transfer.download(MissionType.RALLY)
            else:
                transfer.clear(MissionType.FENCE)
        sent = [m for m in vehicle.received if m.get_type() != "HEARTBEAT"]
        assert len(sent) == 3  # the first try and two resends


def test_px4_wire_has_no_home_and_shifts_jumps() -> None:
    wire = to_wire(ITEMS, MissionType.MISSION, home_at_seq0=False)
    assert [w.seq for w in wire] == [0, 1, 2] and wire[0].current == 1
    assert wire[2].params[0] == 0.0  # plan seq 1 (home = 0) is PX4's seq 0
    items, home = from_wire(wire, MissionType.MISSION, home_at_seq0=False)
    assert home is None and items[2].param1 == 1.0
    assert wire[1].x == 473981018 and wire[2].x == 0


def test_a_legacy_download_keeps_its_float_degrees() -> None:
    """A vehicle answering MISSION_ITEM (float degrees) reads the same as one answering _INT."""
    as_int = to_wire(ITEMS, MissionType.MISSION, home_at_seq0=False)
    legacy = [
        dataclasses.replace(w, x=w.x / 1e7, y=w.y / 1e7, scaled=False)
        if w.frame in GLOBAL_FRAMES
        else dataclasses.replace(w, scaled=False)
        for w in as_int
    ]
    items, _ = from_wire(legacy, MissionType.MISSION, home_at_seq0=False)
    expected, _ = from_wire(as_int, MissionType.MISSION, home_at_seq0=False)
    assert [(i.x, i.y) for i in items] == pytest.approx([(i.x, i.y) for i in expected])
    assert items[1].x == pytest.approx(47.3981018)
