"""The MAVLink contract details against a real drone process, checked with pymavlink.

One COMMAND_ACK per command, idempotent repeats, UNSUPPORTED for unknown commands, refusals with a
STATUSTEXT, REQUEST_MESSAGE / AUTOPILOT_VERSION, SET_MESSAGE_INTERVAL and REQUEST_DATA_STREAM,
the parameter protocol with each personality's integer encoding, SET_MODE, mode names.
"""

from __future__ import annotations

import struct
import time

import pytest
from pymavlink.dialects.v20 import ardupilotmega as mavlink2

from tests.integration.pymavlink_gcs import PymavlinkGcs
from trisar_fleet.contract.personality import Personality

pytestmark = [pytest.mark.integration, pytest.mark.timeout(90)]
SPEEDUP = 4.0


def _acks(gcs: PymavlinkGcs, command: int) -> int:
    return sum(1 for m in gcs.seen if m.get_type() == "COMMAND_ACK" and m.command == command)


def _param(gcs: PymavlinkGcs, name: str) -> object:
    gcs.mav.param_request_read_send(1, 1, name.encode(), -1)
    return gcs.wait_msg("PARAM_VALUE", lambda m: m.param_id == name, 5.0)


@pytest.mark.parametrize("per_process", [1, 2])
def test_commands_acks_and_refusals(fleet, per_process: int) -> None:
    """Also as the second vehicle of a process that runs two, which no client can tell."""
    launcher = fleet(count=per_process, speedup=SPEEDUP, vehicles_per_process=per_process)
    drone = launcher.drones[-1]
    gcs = PymavlinkGcs(drone.gcs_host, drone.gcs_port)
    try:
        gcs.connect()
        me = gcs.conn.target_system
        assert me == per_process
        # Unknown command: exactly one UNSUPPORTED.
        assert gcs.command(31000, 1).result == mavlink2.MAV_RESULT_UNSUPPORTED
        # Take-off while disarmed: refused, with a STATUSTEXT saying why.
        k = len(gcs.seen)
        ack = gcs.command(22, 0, 0, 0, 0, 0, 0, 10.0)
        assert ack.result in (mavlink2.MAV_RESULT_DENIED, mavlink2.MAV_RESULT_TEMPORARILY_REJECTED)
        gcs.wait_msg("STATUSTEXT", lambda m: m.severity <= 4, 5.0, since=k)
        # AUTOPILOT_VERSION once on REQUEST_MESSAGE, with the capability bits clients gate on.
        k = len(gcs.seen)
        assert gcs.command(512, 148).result == mavlink2.MAV_RESULT_ACCEPTED
        ver = gcs.wait_msg("AUTOPILOT_VERSION", lambda m: True, 5.0, since=k)
        for cap in (
            "MAVLINK2",
            "COMMAND_INT",
            "SET_POSITION_TARGET_LOCAL_NED",
            "SET_POSITION_TARGET_GLOBAL_INT",
            "PARAM_ENCODE_C_CAST",
        ):
            assert ver.capabilities & getattr(mavlink2, f"MAV_PROTOCOL_CAPABILITY_{cap}"), cap
        k = len(gcs.seen)
        assert gcs.command(512, 242).result == mavlink2.MAV_RESULT_ACCEPTED
        gcs.wait_msg("HOME_POSITION", lambda m: True, 5.0, since=k)
        assert gcs.command(512, 9999).result == mavlink2.MAV_RESULT_DENIED
        # SET_MESSAGE_INTERVAL: ATTITUDE off, then on at 20 Hz (sim); REQUEST_DATA_STREAM too.
        assert gcs.command(511, 30, -1).result == mavlink2.MAV_RESULT_ACCEPTED
        gcs.pump(0.3)
        n0 = sum(1 for m in gcs.seen if m.get_type() == "ATTITUDE")
        t0 = gcs.last["LOCAL_POSITION_NED"].time_boot_ms
        gcs.wait("2 s sim", lambda: gcs.last["LOCAL_POSITION_NED"].time_boot_ms > t0 + 2000, 5.0)
        assert sum(1 for m in gcs.seen if m.get_type() == "ATTITUDE") == n0
        k = len(gcs.seen)
        assert gcs.command(511, 30, 50_000).result == mavlink2.MAV_RESULT_ACCEPTED
        gcs.wait_msg("ATTITUDE", lambda m: True, 5.0, since=k)
        gcs.mav.request_data_stream_send(me, 1, mavlink2.MAV_DATA_STREAM_POSITION, 1, 0)
        gcs.pump(0.5)
        k = len(gcs.seen)
        t1 = gcs.last["ATTITUDE"].time_boot_ms
        gcs.wait("2 s sim", lambda: gcs.last["ATTITUDE"].time_boot_ms > t1 + 2000, 5.0)
        assert not any(m.get_type() == "GLOBAL_POSITION_INT" for m in gcs.seen[k:])
        # Arm twice: both ACCEPTED, one ACK each; disarm; SET_MODE message; mode names.
        gcs.wait(
            "pre-arm",
            lambda: bool(
                gcs.last["SYS_STATUS"].onboard_control_sensors_health
                & mavlink2.MAV_SYS_STATUS_PREARM_CHECK
            ),
            20.0,
        )
        gcs.mav.set_mode_send(me, mavlink2.MAV_MODE_FLAG_CUSTOM_MODE_ENABLED, 4)
        gcs.wait("GUIDED by SET_MODE", lambda: gcs.mode() == "GUIDED", 5.0)
        before = _acks(gcs, 400)
        assert gcs.command(400, 1).result == mavlink2.MAV_RESULT_ACCEPTED
        assert gcs.command(400, 1).result == mavlink2.MAV_RESULT_ACCEPTED
        gcs.pump(0.3)
        assert _acks(gcs, 400) == before + 2
        gcs.wait("armed", gcs.armed, 5.0)
        assert gcs.command(400, 0, 21196).result == mavlink2.MAV_RESULT_ACCEPTED
        gcs.wait("disarmed", lambda: not gcs.armed(), 5.0)
        k = len(gcs.seen)
        assert gcs.command(176, 1, 7).result == mavlink2.MAV_RESULT_DENIED  # CIRCLE: not flown
        gcs.wait_msg("STATUSTEXT", lambda m: "CIRCLE" in m.text, 5.0, since=k)
        # NAV_TAKEOFF as COMMAND_INT in a relative-altitude frame (position stream back on).
        gcs.mav.request_data_stream_send(me, 1, mavlink2.MAV_DATA_STREAM_POSITION, 5, 1)
        gcs.wait_msg("GLOBAL_POSITION_INT", lambda m: True, 5.0)
        assert gcs.command(400, 1).result == mavlink2.MAV_RESULT_ACCEPTED
        gcs.mav.command_int_send(
            me, 1, mavlink2.MAV_FRAME_GLOBAL_RELATIVE_ALT_INT, 22, 0, 0, 0, 0, 0, 0, 0, 0, 4.0
        )
        ack = gcs.wait_msg("COMMAND_ACK", lambda m: m.command == 22, 5.0)
        assert ack.result == mavlink2.MAV_RESULT_ACCEPTED
        gcs.wait("4 m", lambda: gcs.rel_alt_m() > 3.3, 20.0)
        gcs.wait("climb over", lambda: gcs.mode() == "GUIDED", 10.0)
        assert gcs.rel_alt_m() < 4.5
    finally:
        gcs.close()


@pytest.mark.parametrize("personality", [Personality.ARDUCOPTER, Personality.PX4])
def test_parameter_protocol_and_integer_encoding(fleet, personality: Personality) -> None:
    drone = fleet(count=1, personality=personality, speedup=SPEEDUP).drones[0]
    gcs = PymavlinkGcs(drone.gcs_host, drone.gcs_port)
    try:
        gcs.connect()
        gcs.mav.param_request_list_send(1, 1)
        first = gcs.wait_msg("PARAM_VALUE", lambda m: True, 5.0)
        gcs.wait(
            "all params",
            lambda: (
                len({m.param_index for m in gcs.seen if m.get_type() == "PARAM_VALUE"})
                >= first.param_count
            ),
            5.0,
        )
        names = {m.param_id for m in gcs.seen if m.get_type() == "PARAM_VALUE"}
        assert {"GUID_TIMEOUT", "TKOFF_ALT", "FS_GCS_ENABLE", "SPD_MAX_XY"} <= names
        if personality is Personality.PX4:
            assert {"MIS_TAKEOFF_ALT", "COM_OF_LOSS_T", "COM_OBL_RC_ACT"} <= names
        # Integer parameter: ArduPilot casts, PX4 copies the int32's bytes.
        fs = _param(gcs, "FS_GCS_ENABLE")
        assert fs.param_type == mavlink2.MAV_PARAM_TYPE_INT32
        if personality is Personality.PX4:
            wire = struct.unpack("<f", struct.pack("<i", 2))[0]
            decoded = struct.unpack("<i", struct.pack("<f", fs.param_value))[0]
        else:
            wire, decoded = 2.0, fs.param_value
        assert decoded == 1
        gcs.mav.param_set_send(1, 1, b"FS_GCS_ENABLE", wire, mavlink2.MAV_PARAM_TYPE_INT32)
        gcs.wait_msg(
            "PARAM_VALUE",
            lambda m: m.param_id == "FS_GCS_ENABLE" and abs(m.param_value - wire) < 1e-30,
            5.0,
        )
        # Out of range: refused, value unchanged, STATUSTEXT.
        k = len(gcs.seen)
        gcs.mav.param_set_send(1, 1, b"TKOFF_ALT", 1e6, mavlink2.MAV_PARAM_TYPE_REAL32)
        back = gcs.wait_msg("PARAM_VALUE", lambda m: m.param_id == "TKOFF_ALT", 5.0, since=k)
        assert back.param_value == pytest.approx(10.0)
        gcs.wait_msg("STATUSTEXT", lambda m: "TKOFF_ALT" in m.text, 5.0, since=k)
        gcs.mav.param_set_send(1, 1, b"TKOFF_ALT", float("nan"), mavlink2.MAV_PARAM_TYPE_REAL32)
        assert _param(gcs, "TKOFF_ALT").param_value == pytest.approx(10.0)
    finally:
        gcs.close()


def _stream_setpoints(gcs: PymavlinkGcs, until: object, timeout_s: float) -> None:
    """Send a zero velocity setpoint every pump (~20 Hz wall) until until() holds."""
    deadline = time.monotonic() + timeout_s
    while not until():  # type: ignore[operator]
        assert time.monotonic() < deadline, "condition not reached while streaming"
        gcs.mav.set_position_target_local_ned_send(
            0, 1, 1, 1, 3527, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0
        )
        gcs.pump(0.05)


def test_px4_offboard_gate_and_offboard_loss(fleet) -> None:
    drone = fleet(count=1, personality=Personality.PX4, speedup=2.0).drones[0]
    gcs = PymavlinkGcs(drone.gcs_host, drone.gcs_port)
    try:
        hb = gcs.connect()
        assert hb.autopilot == mavlink2.MAV_AUTOPILOT_PX4 and gcs.mode() == "POSCTL"
        gcs.wait(
            "pre-arm",
            lambda: (
                "SYS_STATUS" in gcs.last
                and bool(
                    gcs.last["SYS_STATUS"].onboard_control_sensors_health
                    & mavlink2.MAV_SYS_STATUS_PREARM_CHECK
                )
            ),
            20.0,
        )
        assert gcs.command(400, 1).result == mavlink2.MAV_RESULT_ACCEPTED
        nan = float("nan")
        assert gcs.command(22, nan, nan, nan, nan, nan, nan, nan).result == 0  # MIS_TAKEOFF_ALT
        gcs.wait("LOITER after take-off", lambda: gcs.mode() == "LOITER", 30.0)
        assert gcs.rel_alt_m() > 9.0
        assert gcs.command(176, 1, 6, 0).result == mavlink2.MAV_RESULT_TEMPORARILY_REJECTED
        t0 = gcs.last["LOCAL_POSITION_NED"].time_boot_ms
        _stream_setpoints(
            gcs, lambda: gcs.last["LOCAL_POSITION_NED"].time_boot_ms > t0 + 1500, 10.0
        )

        def offboard() -> bool:  # (re)ask while streaming, as MAVSDK's retries do
            gcs.mav.command_long_send(1, 1, 176, 0, 1, 6, 0, 0, 0, 0, 0)
            return gcs.mode() == "OFFBOARD"

        _stream_setpoints(gcs, offboard, 10.0)

        def echoed_global_int() -> bool:  # SET_POSITION_TARGET_GLOBAL_INT, frame 6, 2 m/s north
            gcs.mav.set_position_target_global_int_send(
                0, 1, 1, 6, 3527, 0, 0, 0, 2.0, 0, 0, 0, 0, 0, 0, 0
            )
            t = gcs.last.get("POSITION_TARGET_LOCAL_NED")
            return t is not None and abs(t.vx - 2.0) < 1e-6

        deadline = time.monotonic() + 10.0
        while not echoed_global_int():
            assert time.monotonic() < deadline, "GLOBAL_INT setpoint not echoed"
            gcs.pump(0.05)
        k = len(gcs.seen)
        t_last = gcs.last["LOCAL_POSITION_NED"].time_boot_ms  # setpoints stop here
        gcs.wait("offboard loss", lambda: gcs.mode() != "OFFBOARD", 10.0)
        lost_after_s = (gcs.last["LOCAL_POSITION_NED"].time_boot_ms - t_last) / 1000.0
        assert gcs.mode() == "LOITER" and 0.9 <= lost_after_s <= 2.0
        gcs.wait_msg("STATUSTEXT", lambda m: "offboard lost" in m.text, 5.0, since=k)
    finally:
        gcs.close()


def test_telemetry_of_a_pass_leaves_in_whole_frame_datagrams(fleet) -> None:
    import socket

    from trisar_fleet.mavlink.endpoint import BATCH_MAX_BYTES

    drone = fleet(count=1, speedup=SPEEDUP).drones[0]
    with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as sock:
        sock.bind((drone.gcs_host, drone.gcs_port))
        sock.settimeout(5.0)
        frames_per_datagram = []
        deadline = time.monotonic() + 3.0
        while time.monotonic() < deadline:
            data = sock.recv(65535)
            parser = mavlink2.MAVLink(None)  # one datagram on its own, as a UDP client reads it
            msgs = parser.parse_buffer(data) or []
            assert msgs and parser.buf_len() == 0, "a datagram ended inside a frame"
            assert all(m.get_type() != "BAD_DATA" for m in msgs)
            assert len(data) <= BATCH_MAX_BYTES or len(msgs) == 1
            frames_per_datagram.append(len(msgs))
    assert max(frames_per_datagram) > 1  # a pass's messages share a datagram
