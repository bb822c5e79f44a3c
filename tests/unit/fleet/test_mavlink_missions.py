"""The mission protocol server against a fake vehicle and a fake clock: requests, retries, kinds."""

from __future__ import annotations

from pymavlink.dialects.v20 import ardupilotmega as mavlink2

from trisar_fleet.contract.frames import GeodeticOrigin
from trisar_fleet.mavlink.codec import LinkCounters
from trisar_fleet.mavlink.missions import REQUEST_RETRIES, REQUEST_RETRY_S, MissionServer
from trisar_fleet.vehicle.mission import MissionItem, MissionStore, MissionType
from trisar_fleet.vehicle.types import Accepted, VehicleState

ORIGIN = GeodeticOrigin(47.0, 8.0, 400.0)
STATE = VehicleState(
    0.0, (0, 0, 0), (0, 0, 0), (0, 0, 0), (0, 0, 0), (0, 0, 0), 100.0, None, False, True, True,
    (0.0, 0.0, 0.0),
)  # fmt: skip


class FakeVehicle:
    def __init__(self) -> None:
        self.store = MissionStore()

    def state(self) -> VehicleState:
        return STATE

    def mission_items(self, mission_type: MissionType) -> tuple[MissionItem, ...]:
        return self.store.items(mission_type)

    def mission_change_denied(self, mission_type: MissionType) -> str | None:
        return None

    def store_mission(self, mission_type, items):
        return self.store.replace(mission_type, items)

    def clear_mission(self, mission_type):
        self.store.clear(mission_type)

    def set_mission_current(self, seq: int):
        return Accepted()


class Rig:
    """A server, what it sent, and a client that packs messages the way a GCS would."""

    def __init__(self) -> None:
        self.now = 100.0
        self.sent: list = []
        self.vehicle = FakeVehicle()
        vehicle_mav = mavlink2.MAVLink(None, srcSystem=1, srcComponent=1)
        self.server = MissionServer(
            self.vehicle,
            vehicle_mav,
            self.sent.append,
            origin=ORIGIN,
            home_at_zero=False,
            counters=LinkCounters(),
            statustext=lambda text: None,
            clock=lambda: self.now,
        )
        self._client = mavlink2.MAVLink(None, srcSystem=255, srcComponent=190)
        self._parser = mavlink2.MAVLink(None)

    def recv(self, msg):
        """Return msg as the vehicle would parse it (with the client's header)."""
        return self._parser.parse_char(msg.pack(self._client))

    def kinds(self) -> list[str]:
        out = [m.get_type() for m in self.sent]
        self.sent.clear()
        return out

    def item(self, seq: int, legacy: bool):
        c = self._client
        if legacy:
            return self.recv(
                c.mission_item_encode(1, 1, seq, 3, 16, 0, 1, 0, 0, 0, 0, 47.0, 8.0, 10)
            )
        return self.recv(
            c.mission_item_int_encode(1, 1, seq, 6, 16, 0, 1, 0, 0, 0, 0, 470000000, 80000000, 10)
        )


def test_requests_alternate_until_answered_then_keep_the_answered_kind() -> None:
    rig = Rig()
    rig.server.on_count(rig.recv(rig._client.mission_count_encode(1, 1, 2, 0)))
    assert rig.kinds() == ["MISSION_REQUEST_INT"]
    rig.now += REQUEST_RETRY_S
    rig.server.service()
    assert rig.kinds() == ["MISSION_REQUEST"]  # DroneKit answers only this one
    rig.server.on_item(rig.item(0, legacy=True))
    assert rig.kinds() == ["MISSION_REQUEST"]
    rig.now += REQUEST_RETRY_S
    rig.server.service()
    assert rig.kinds() == ["MISSION_REQUEST"]  # answered once: no more alternation
    rig.server.on_item(rig.item(1, legacy=True))
    ack = rig.sent[-1]
    assert ack.get_type() == "MISSION_ACK" and ack.type == mavlink2.MAV_MISSION_ACCEPTED
    stored = rig.vehicle.store.items(MissionType.MISSION)
    assert [i.x for i in stored] == [470000000, 470000000]  # float degrees stored as 1e7


def test_unsupported_nack_asks_for_int_and_silence_cancels() -> None:
    rig = Rig()
    rig.server.on_request(
        rig.recv(rig._client.mission_request_encode(1, 1, 0, 0)), legacy=True
    )  # a legacy client...
    rig.kinds()
    rig.server.on_count(rig.recv(rig._client.mission_count_encode(1, 1, 3, 0)))
    assert rig.kinds() == ["MISSION_REQUEST"]  # ...is asked the legacy way first
    rig.server.on_ack(rig.recv(rig._client.mission_ack_encode(1, 1, 3, 0)))  # MAVSDK's nack
    assert rig.kinds() == ["MISSION_REQUEST_INT"]
    rig.server.on_item(rig.item(0, legacy=False))
    rig.kinds()
    for _ in range(REQUEST_RETRIES):
        rig.now += REQUEST_RETRY_S
        rig.server.service()
        assert rig.kinds() == ["MISSION_REQUEST_INT"]
    rig.now += REQUEST_RETRY_S
    rig.server.service()
    ack = rig.sent[-1]
    assert ack.type == mavlink2.MAV_MISSION_OPERATION_CANCELLED
    assert rig.vehicle.store.items(MissionType.MISSION) == ()


def test_a_legacy_request_answered_with_an_int_item_stays_legacy() -> None:
    rig = Rig()  # DroneKit: downloads with MISSION_REQUEST, uploads the _INT items it got
    rig.server.on_request(rig.recv(rig._client.mission_request_encode(1, 1, 0, 0)), legacy=True)
    rig.kinds()
    rig.server.on_count(rig.recv(rig._client.mission_count_encode(1, 1, 2, 0)))
    assert rig.kinds() == ["MISSION_REQUEST"]
    rig.server.on_item(rig.item(0, legacy=False))
    assert rig.kinds() == ["MISSION_REQUEST"]
    rig.server.on_item(rig.item(1, legacy=False))
    assert rig.sent[-1].type == mavlink2.MAV_MISSION_ACCEPTED
