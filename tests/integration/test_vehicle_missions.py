"""The mission protocol, goto and position targets against a real drone process, with pymavlink.

Every refused upload answers its MAV_MISSION_RESULT and leaves the stored mission exactly as the
download before it showed. Flight checks are bounded by sim time (time_boot_ms) and generous
wall-clock waits, never by tight wall-clock thresholds.
"""

from __future__ import annotations

import math

import pytest
from pymavlink.dialects.v20 import ardupilotmega as mavlink2

from tests.integration.mission_client import (
    NAN,
    Item,
    download,
    fields,
    send_item,
    upload,
    waypoint,
)
from tests.integration.pymavlink_gcs import PymavlinkGcs
from trisar_fleet.contract.frames import enu_to_geodetic
from trisar_fleet.contract.personality import Personality
from trisar_fleet.drone import DEFAULT_ORIGIN

pytestmark = [pytest.mark.integration, pytest.mark.timeout(180)]
SPEEDUP = 4.0
R = mavlink2  # MAV_MISSION_* results


def _geo(east: float, north: float) -> tuple[float, float]:
    lat, lon, _ = enu_to_geodetic((east, north, 0.0), DEFAULT_ORIGIN)
    return lat, lon


def _connect(fleet, personality: Personality) -> PymavlinkGcs:
    drone = fleet(count=1, personality=personality, speedup=SPEEDUP).drones[0]
    gcs = PymavlinkGcs(drone.gcs_host, drone.gcs_port)
    gcs.connect()
    return gcs


def _plan(home_slot: bool) -> list[Item]:
    square = [waypoint(*_geo(e, n), 10.0) for e, n in ((20, 0), (20, 20), (0, 20))]
    items = [Item(22, z=10.0), *square, Item(20)]
    return [waypoint(*_geo(0, 0), 0.0), *items] if home_slot else items


def _cancel(gcs: PymavlinkGcs) -> None:
    gcs.mav.mission_ack_send(
        gcs.conn.target_system, gcs.conn.target_component, R.MAV_MISSION_OPERATION_CANCELLED, 0
    )


def _raw_upload(gcs: PymavlinkGcs, count: int, sends: list[tuple[int, Item]], mission_type=0):
    """Announce count items, send the given (seq, item)s one per request; return the ACKs."""
    start = len(gcs.seen)
    gcs.mav.mission_count_send(
        gcs.conn.target_system, gcs.conn.target_component, count, mission_type
    )
    for seq, item in sends:
        gcs.wait(
            "a request",
            lambda: (
                any(m.get_type().startswith("MISSION_REQUEST") for m in gcs.seen[start:])
                or any(m.get_type() == "MISSION_ACK" for m in gcs.seen[start:])
            ),
            10.0,
        )
        send_item(gcs, seq, item)
        gcs.pump(0.2)
    gcs.pump(0.3)
    return [m for m in gcs.seen[start:] if m.get_type() == "MISSION_ACK"]


@pytest.mark.parametrize("personality", [Personality.ARDUCOPTER, Personality.PX4])
def test_refused_uploads_answer_their_result_and_change_nothing(fleet, personality) -> None:
    gcs = _connect(fleet, personality)
    home_slot = personality is Personality.ARDUCOPTER
    try:
        plan = _plan(home_slot)
        assert upload(gcs, plan).type == R.MAV_MISSION_ACCEPTED
        stored = fields(download(gcs))
        assert len(stored) == len(plan)
        wp = plan[2]
        bad_cases = [
            ("latitude x = INT32_MAX", 3, [(0, plan[0]), (1, Item(16, z=5.0, x=2**31 - 1))],
             R.MAV_MISSION_INVALID_PARAM5_X),
            ("latitude out of range", 2, [(0, plan[0]), (1, Item(16, 950_000_000, 1, 5.0))],
             R.MAV_MISSION_INVALID_PARAM5_X),
            ("longitude out of range", 2, [(0, plan[0]), (1, Item(16, 1, 1_900_000_000, 5.0))],
             R.MAV_MISSION_INVALID_PARAM6_Y),
            ("NaN altitude", 2, [(0, plan[0]), (1, Item(16, wp.x, wp.y, NAN))],
             R.MAV_MISSION_INVALID_PARAM7),
            ("local frame", 2, [(0, plan[0]), (1, Item(16, wp.x, wp.y, 5.0, frame=1))],
             R.MAV_MISSION_UNSUPPORTED_FRAME),
            ("terrain frame", 2, [(0, plan[0]), (1, Item(16, wp.x, wp.y, 5.0, frame=11))],
             R.MAV_MISSION_UNSUPPORTED_FRAME),
            ("unsupported command", 2, [(0, plan[0]), (1, Item(183, params=(1, 1500, 0, 0)))],
             R.MAV_MISSION_UNSUPPORTED),
            ("jump out of the plan", 2, [(0, plan[0]), (1, Item(177, params=(9, 1, 0, 0)))],
             R.MAV_MISSION_INVALID_PARAM1),
            ("gap", 3, [(0, plan[0]), (2, wp)], R.MAV_MISSION_INVALID_SEQUENCE),
            ("duplicate of an older item", 3, [(0, plan[0]), (1, wp), (0, plan[0])],
             R.MAV_MISSION_INVALID_SEQUENCE),
            ("beyond the count", 2, [(0, plan[0]), (5, wp)], R.MAV_MISSION_INVALID_SEQUENCE),
        ]  # fmt: skip
        for name, count, sends, expected in bad_cases:
            acks = _raw_upload(gcs, count, sends)
            assert acks and acks[0].type == expected, (name, [a.type for a in acks])
            _cancel(gcs)
            assert fields(download(gcs)) == stored, name
        # MISSION_ITEM (float degrees, DroneKit's kind) with a NaN latitude.
        start = len(gcs.seen)
        gcs.mav.mission_count_send(gcs.conn.target_system, gcs.conn.target_component, 2, 0)
        gcs.wait_msg("MISSION_REQUEST_INT", lambda m: m.seq == 0, 5.0, start)
        send_item(gcs, 0, plan[0])
        gcs.wait_msg("MISSION_REQUEST_INT", lambda m: m.seq == 1, 5.0, start)
        gcs.mav.mission_item_send(
            gcs.conn.target_system, gcs.conn.target_component, 1, 3, 16, 0, 1,
            0, 0, 0, 0, NAN, 149.0, 10.0,
        )  # fmt: skip
        ack = gcs.wait_msg("MISSION_ACK", lambda m: True, 5.0, start)
        assert ack.type == R.MAV_MISSION_INVALID_PARAM5_X
        assert fields(download(gcs)) == stored
        since = len(gcs.seen)
        gcs.mav.mission_count_send(gcs.conn.target_system, gcs.conn.target_component, 5000, 0)
        ack = gcs.wait_msg("MISSION_ACK", lambda m: True, 5.0, since)
        assert ack.type == R.MAV_MISSION_NO_SPACE
        since = len(gcs.seen)
        gcs.mav.mission_count_send(gcs.conn.target_system, gcs.conn.target_component, 2, 7)
        assert gcs.wait_msg("MISSION_ACK", lambda m: True, 5.0, since).type == (
            R.MAV_MISSION_UNSUPPORTED
        )
        # Announced 3, sent 1, then silence: the vehicle re-requests, then gives up.
        acks = _raw_upload(gcs, 3, [(0, plan[0])])
        assert not acks
        gcs.wait_msg("MISSION_ACK", lambda m: True, 15.0)
        late = [m for m in gcs.seen if m.get_type() == "MISSION_ACK"][-1]
        assert late.type == R.MAV_MISSION_OPERATION_CANCELLED
        assert fields(download(gcs)) == stored
        # A polygon fence whose vertex count lies is refused as a whole.
        corners = [_geo(-50, -50), _geo(50, -50), _geo(50, 50)]
        v = [
            Item(5001, round(la * 1e7), round(lo * 1e7), 0.0, 5, (4, 0, 0, 0), mission_type=1)
            for la, lo in corners
        ]
        assert upload(gcs, v, mission_type=1).type == R.MAV_MISSION_INVALID_PARAM1
        assert download(gcs, mission_type=1) == []
        # Clearing works, and the next download is empty (ArduCopter: home only).
        since = len(gcs.seen)
        gcs.mav.mission_clear_all_send(gcs.conn.target_system, gcs.conn.target_component, 0)
        assert gcs.wait_msg("MISSION_ACK", lambda m: True, 5.0, since).type == 0
        assert len(download(gcs)) == (1 if home_slot else 0)
    finally:
        gcs.close()


def _takeoff(gcs: PymavlinkGcs, alt_m: float = 10.0) -> None:
    gcs.wait(
        "pre-arm ok",
        lambda: (
            "SYS_STATUS" in gcs.last
            and bool(
                gcs.last["SYS_STATUS"].onboard_control_sensors_health
                & mavlink2.MAV_SYS_STATUS_PREARM_CHECK
            )
        ),
        30.0,
    )
    gcs.conn.set_mode("GUIDED")
    gcs.wait("GUIDED", lambda: gcs.mode() == "GUIDED", 5.0)
    assert gcs.command(400, 1).result == 0
    assert gcs.command(22, 0, 0, 0, 0, 0, 0, alt_m).result == 0
    gcs.wait("climbed", lambda: gcs.rel_alt_m() > alt_m - 0.5, 60.0)


def _local(gcs: PymavlinkGcs) -> tuple[float, float, float]:
    m = gcs.last["LOCAL_POSITION_NED"]
    return m.x, m.y, m.z


def _near(gcs: PymavlinkGcs, ned: tuple[float, float, float], tol_m: float) -> bool:
    return "LOCAL_POSITION_NED" in gcs.last and math.dist(_local(gcs), ned) < tol_m


def test_arducopter_ekf_capabilities_goto_and_position_targets(fleet) -> None:
    gcs = _connect(fleet, Personality.ARDUCOPTER)
    try:
        since = len(gcs.seen)
        assert gcs.command(512, 148).result == 0
        caps = gcs.wait_msg("AUTOPILOT_VERSION", lambda m: True, 5.0, since).capabilities
        for bit in ("MISSION_INT", "MISSION_FENCE", "MISSION_RALLY"):
            assert caps & getattr(mavlink2, f"MAV_PROTOCOL_CAPABILITY_{bit}"), bit
        _takeoff(gcs)
        ekf = gcs.last["EKF_STATUS_REPORT"].flags
        assert ekf & mavlink2.EKF_PRED_POS_HORIZ_ABS and not ekf & mavlink2.EKF_CONST_POS_MODE
        # DroneKit's simple_goto: MISSION_ITEM (float degrees), current = 2, relative altitude.
        lat, lon = _geo(30.0, 40.0)
        since = len(gcs.seen)
        gcs.mav.mission_item_send(
            gcs.conn.target_system, gcs.conn.target_component, 0, 3, 16, 2, 0,
            0, 0, 0, 0, lat, lon, 15.0,
        )  # fmt: skip
        ack = gcs.wait_msg("MISSION_ACK", lambda m: True, 5.0, since)
        texts = [m.text for m in gcs.seen if m.get_type() == "STATUSTEXT"]
        assert ack.type == 0, (texts, gcs.rel_alt_m())
        gcs.wait("goto arrived", lambda: _near(gcs, (40.0, 30.0, -15.0), 1.0), 60.0)
        target = gcs.wait_msg("POSITION_TARGET_LOCAL_NED", lambda m: True, 5.0)
        # MISSION_ITEM carries float32 degrees: about 1 m of resolution at this longitude.
        assert (target.x, target.y, target.z) == pytest.approx((40.0, 30.0, -15.0), abs=1.0)
        nav = gcs.wait_msg("NAV_CONTROLLER_OUTPUT", lambda m: True, 5.0)
        assert nav.wp_dist <= 1
        # SET_POSITION_TARGET_LOCAL_NED, position only (3576), LOCAL_NED.
        gcs.mav.set_position_target_local_ned_send(
            0, gcs.conn.target_system, gcs.conn.target_component, 1, 3576,
            -10.0, 5.0, -12.0, 0, 0, 0, 0, 0, 0, 0, 0,
        )  # fmt: skip
        gcs.wait("position target", lambda: _near(gcs, (-10.0, 5.0, -12.0), 1.0), 60.0)
        # BODY_OFFSET_NED: 10 m ahead of the vehicle, along its heading.
        start = _local(gcs)
        yaw = gcs.last["ATTITUDE"].yaw
        gcs.mav.set_position_target_local_ned_send(
            0, gcs.conn.target_system, gcs.conn.target_component, 9, 3576,
            10.0, 0.0, 0.0, 0, 0, 0, 0, 0, 0, 0, 0,
        )  # fmt: skip
        ahead = (start[0] + 10.0 * math.cos(yaw), start[1] + 10.0 * math.sin(yaw), start[2])
        gcs.wait("body offset target", lambda: _near(gcs, ahead, 1.5), 60.0)
        assert gcs.command(178, 1, 3.0, -1).result == 0  # DO_CHANGE_SPEED ground 3 m/s
        assert gcs.command(115, 90, 30, 1, 0).result == 0  # CONDITION_YAW east, absolute
        gcs.wait("heading east", lambda: abs(gcs.last["VFR_HUD"].heading - 90) <= 3, 30.0)
        assert gcs.command(179, 1).result == 0  # DO_SET_HOME here
        home = gcs.wait_msg("HOME_POSITION", lambda m: abs(m.x - ahead[0]) < 2.0, 10.0)
        assert abs(home.z - ahead[2]) < 2.0
        # Terrain frames are refused: there is no terrain.
        since = len(gcs.seen)
        gcs.mav.command_int_send(
            gcs.conn.target_system, gcs.conn.target_component, 11, 192, 0, 0,
            -1, 1, 0, NAN, round(lat * 1e7), round(lon * 1e7), 10.0,
        )  # fmt: skip
        assert gcs.wait_msg("COMMAND_ACK", lambda m: m.command == 192, 5.0, since).result == (
            mavlink2.MAV_RESULT_DENIED
        )
    finally:
        gcs.close()
