"""ArduCopter AUTO over pymavlink, and 10,000 fuzzed mission-protocol datagrams at it in flight.

The AUTO flight: a mission with home at seq 0 is uploaded, the copter takes off in GUIDED and
flies it in AUTO; MISSION_ITEM_REACHED comes for every item in order, an upload while it flies is
DENIED and changes nothing, and the final NAV_LAND disarms it where the item says. The fuzz: the
copter loiters at a mission's NAV_LOITER_UNLIM while a seeded flood of mission-protocol messages
(random fields, unsupported types, bit flips, truncations; from another ground station) arrives;
afterwards mission, fence and rally download unchanged and the copter still loiters in AUTO.
"""

from __future__ import annotations

import math
import socket

import numpy as np
import pytest
from pymavlink.dialects.v20 import ardupilotmega as mavlink2

from tests.integration.mission_client import Item, download, fields, upload, waypoint
from tests.integration.pymavlink_gcs import PymavlinkGcs
from tests.integration.test_vehicle_missions import _geo, _takeoff
from trisar_fleet.contract.personality import Personality

pytestmark = [pytest.mark.integration, pytest.mark.timeout(240)]
SPEEDUP = 4.0
SEED = 20261216
TOTAL = 10_000
CHUNK = 250


def _connect(fleet) -> PymavlinkGcs:
    drone = fleet(count=1, personality=Personality.ARDUCOPTER, speedup=SPEEDUP).drones[0]
    gcs = PymavlinkGcs(drone.gcs_host, drone.gcs_port)
    gcs.connect()
    gcs.local_port = drone.local_port  # type: ignore[attr-defined]
    return gcs


def test_arducopter_auto_reports_progress_denies_uploads_and_lands(fleet) -> None:
    gcs = _connect(fleet)
    try:
        land_lat, land_lon = _geo(0.0, 30.0)
        plan = [
            waypoint(*_geo(0, 0), 0.0),  # home slot
            Item(22, z=10.0),
            waypoint(*_geo(30, 0), 10.0),
            Item(178, params=(1.0, 5.0, -1.0, 0.0)),
            waypoint(*_geo(30, 30), 12.0, hold_s=2.0),
            Item(21, round(land_lat * 1e7), round(land_lon * 1e7), 0.0),
        ]
        assert upload(gcs, plan).type == mavlink2.MAV_MISSION_ACCEPTED
        stored = fields(download(gcs))
        _takeoff(gcs, 5.0)
        gcs.conn.set_mode("AUTO")
        gcs.wait("AUTO", lambda: gcs.mode() == "AUTO", 5.0)
        gcs.wait_msg("MISSION_ITEM_REACHED", lambda m: m.seq == 2, 60.0, since=0)
        since = len(gcs.seen)
        gcs.mav.mission_count_send(gcs.conn.target_system, gcs.conn.target_component, 2, 0)
        ack = gcs.wait_msg("MISSION_ACK", lambda m: True, 5.0, since)
        assert ack.type == mavlink2.MAV_MISSION_DENIED
        assert fields(download(gcs)) == stored
        gcs.wait("disarmed after NAV_LAND", lambda: not gcs.armed(), 120.0)
        reached = [m.seq for m in gcs.seen if m.get_type() == "MISSION_ITEM_REACHED"]
        assert reached == [1, 2, 3, 4, 5]
        currents = {m.seq for m in gcs.seen if m.get_type() == "MISSION_CURRENT"}
        assert {1, 2, 4, 5} <= currents
        pos = gcs.last["LOCAL_POSITION_NED"]
        assert math.hypot(pos.x - 30.0, pos.y) < 1.5, (pos.x, pos.y)
    finally:
        gcs.close()


def _mission_frames(rng: np.random.Generator, sysid: int) -> list[bytes]:
    """Seeded mission-protocol datagrams from another ground station (sysid 250)."""
    mav = mavlink2.MAVLink(None, srcSystem=250, srcComponent=190)
    types = (0, 0, 0, 3, 7, 255)  # mission (denied in flight) and types the vehicle has not
    out: list[bytes] = []
    for _ in range(TOTAL):
        kind = int(rng.integers(0, 7))
        mtype = types[int(rng.integers(0, len(types)))]
        seq = int(rng.integers(0, 70000)) % 65536
        f = [float(v) for v in rng.normal(0.0, 1e3, 4)]
        if rng.random() < 0.1:
            f[int(rng.integers(0, 4))] = float(rng.choice([np.nan, np.inf, -np.inf]))
        if kind == 0:
            msg = mav.mission_count_encode(sysid, 1, int(rng.integers(0, 3000)), mtype)
        elif kind == 1:
            x, y = (int(v) for v in rng.integers(-(2**31), 2**31, 2))
            msg = mav.mission_item_int_encode(
                sysid, 1, seq % 8, int(rng.integers(0, 20)), int(rng.integers(0, 6000)),
                int(rng.integers(0, 4)), 1, *f, x, y, f[0], mtype,
            )  # fmt: skip
        elif kind == 2:
            msg = mav.mission_item_encode(
                sysid, 1, seq % 8, int(rng.integers(0, 20)), int(rng.integers(0, 6000)),
                int(rng.integers(0, 4)), 1, *f, f[1], f[2], f[3], mtype,
            )  # fmt: skip
        elif kind == 3:
            msg = mav.mission_request_int_encode(sysid, 1, seq, mtype)
        elif kind == 4:
            msg = mav.mission_request_list_encode(sysid, 1, mtype)
        elif kind == 5:
            msg = mav.mission_ack_encode(sysid, 1, int(rng.integers(0, 20)), mtype)
        else:
            msg = mav.mission_clear_all_encode(sysid, 1, mtype)
        frame = bytearray(msg.pack(mav))
        r = rng.random()
        if r < 0.2:
            frame = frame[: int(rng.integers(1, len(frame)))]
        elif r < 0.4:
            bit = int(rng.integers(0, (len(frame) - 10) * 8))
            frame[10 + bit // 8] ^= 1 << (bit % 8)
        out.append(bytes(frame))
    return out


def test_fuzzed_mission_protocol_changes_nothing_in_flight(fleet) -> None:
    gcs = _connect(fleet)
    try:
        gcs.mav.param_set_send(1, 1, b"FS_GCS_TIMEOUT", 60.0, 9)  # the flood may delay beats
        loiter_lat, loiter_lon = _geo(20.0, 0.0)
        plan = [
            waypoint(*_geo(0, 0), 0.0),
            Item(22, z=10.0),
            Item(17, round(loiter_lat * 1e7), round(loiter_lon * 1e7), 10.0),
        ]
        assert upload(gcs, plan).type == 0
        circle = [Item(5003, *_e7(0, 0), 0.0, 5, (200.0, 0, 0, 0), mission_type=1)]
        assert upload(gcs, circle, mission_type=1).type == 0
        rally = [Item(5100, *_e7(-40, 0), 15.0, mission_type=2)]
        assert upload(gcs, rally, mission_type=2).type == 0
        before = [fields(download(gcs, t)) for t in (0, 1, 2)]
        _takeoff(gcs, 5.0)
        gcs.conn.set_mode("AUTO")
        gcs.wait("AUTO", lambda: gcs.mode() == "AUTO", 5.0)
        gcs.wait("loitering", lambda: _near(gcs, (20.0, 0.0), 1.0), 60.0)

        datagrams = _mission_frames(np.random.default_rng(SEED), gcs.conn.target_system)
        with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as tx:
            target = ("127.0.0.1", gcs.local_port)  # type: ignore[attr-defined]
            for i in range(0, TOTAL, CHUNK):
                for d in datagrams[i : i + CHUNK]:
                    tx.sendto(d, target)
                k, index = len(gcs.seen), i // CHUNK % 30
                gcs.mav.param_request_read_send(1, 1, b"", index)  # flow control (see fuzz test)
                gcs.wait_msg("PARAM_VALUE", lambda m, j=index: m.param_index == j, 60.0, since=k)
                assert gcs.mode() == "AUTO" and gcs.armed()
                assert _near(gcs, (20.0, 0.0), 1.5), "the copter moved during the flood"
        after = [fields(download(gcs, t)) for t in (0, 1, 2)]
        assert after == before
        assert gcs.wait_msg("MISSION_CURRENT", lambda m: True, 5.0).seq == 2
    finally:
        gcs.close()


def _e7(east: float, north: float) -> tuple[int, int]:
    lat, lon = _geo(east, north)
    return round(lat * 1e7), round(lon * 1e7)


def _near(gcs: PymavlinkGcs, east_north: tuple[float, float], tol_m: float) -> bool:
    m = gcs.last.get("LOCAL_POSITION_NED")
    return m is not None and math.hypot(m.y - east_north[0], m.x - east_north[1]) < tol_m
