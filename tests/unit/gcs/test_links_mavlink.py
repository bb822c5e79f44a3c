"""The MAVLink link against a scripted fake autopilot on a loopback socket (no drone process)."""

from __future__ import annotations

import math
import socket
import threading
from collections.abc import Callable, Iterator
from pathlib import Path
from typing import Any

import numpy as np
import pytest
from pymavlink import mavutil
from pymavlink.dialects.v20 import common as mav

from tests.conftest import find_free_port
from trisar_fleet.contract.personality import FlightMode, Personality
from trisar_gcs.errors import CommandRejected, CommandTimeout, ConnectTimeout
from trisar_gcs.links.mavframe import scan_frames, split_frames
from trisar_gcs.links.mavlink_link import (
    GCS_COMPONENT_ID,
    GCS_SYSTEM_ID,
    VELOCITY_ONLY_TYPE_MASK,
    MavlinkLink,
    arm_command,
    mode_command,
    takeoff_command,
    velocity_setpoint_frame,
)

Answer = Callable[[Any], list[tuple[str, dict[str, Any]]]]


class FakeAutopilot:
    """Sends heartbeats to the link's port and answers what it receives with `answer(msg)`."""

    def __init__(self, gcs_port: int, autopilot: int, answer: Answer, sysid: int = 3) -> None:
        self.sock = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
        self.sock.bind(("127.0.0.1", 0))
        self.sock.settimeout(0.05)
        self.gcs = ("127.0.0.1", gcs_port)
        self.mav = mav.MAVLink(self, sysid, 1)
        self.autopilot = autopilot
        self.answer = answer
        self.received: list[Any] = []
        self.stop = threading.Event()
        self.thread = threading.Thread(target=self._loop, daemon=True)

    def write(self, buf: bytes) -> None:
        self.sock.sendto(bytes(buf), self.gcs)

    def heartbeat(self) -> None:
        self.mav.heartbeat_send(mav.MAV_TYPE_QUADROTOR, self.autopilot, 1, 4, mav.MAV_STATE_STANDBY)

    def _loop(self) -> None:
        parser = mav.MAVLink(None)
        while not self.stop.is_set():
            self.heartbeat()
            try:
                data = self.sock.recv(65535)
            except TimeoutError:
                continue
            for msg in parser.parse_buffer(data) or []:
                self.received.append(msg)
                for name, fields in self.answer(msg):
                    getattr(self.mav, f"{name}_send")(**fields)

    def __enter__(self) -> FakeAutopilot:
        self.thread.start()
        return self

    def __exit__(self, *exc: object) -> None:
        self.stop.set()
        self.thread.join(2.0)
        self.sock.close()


def ack(command: int, result: int) -> tuple[str, dict[str, Any]]:
    return ("command_ack", {"command": command, "result": result})


def text(s: str) -> tuple[str, dict[str, Any]]:
    return ("statustext", {"severity": mav.MAV_SEVERITY_WARNING, "text": s.encode()})


@pytest.fixture
def port() -> int:
    return find_free_port()


def _link_with(
    port: int, answer: Answer, autopilot: int = mav.MAV_AUTOPILOT_ARDUPILOTMEGA, **kw: Any
) -> Iterator[tuple[MavlinkLink, FakeAutopilot]]:
    with (
        MavlinkLink(f"udpin:127.0.0.1:{port}", **kw) as link,
        FakeAutopilot(port, autopilot, answer) as vehicle,
    ):
        link.wait_heartbeat(3.0)
        yield link, vehicle


def test_heartbeat_gives_system_id_and_personality(port: int) -> None:
    for autopilot, personality in (
        (mav.MAV_AUTOPILOT_ARDUPILOTMEGA, Personality.ARDUCOPTER),
        (mav.MAV_AUTOPILOT_PX4, Personality.PX4),
    ):
        for link, _ in _link_with(port, lambda m: [], autopilot):
            assert link.system_id == 3
            assert link.personality is personality
            assert link.heartbeat is not None and link.heartbeat.armed is False


def test_no_heartbeat_is_a_connect_timeout(port: int) -> None:
    with MavlinkLink(f"udpin:127.0.0.1:{port}") as link, pytest.raises(ConnectTimeout):
        link.wait_heartbeat(0.2)


def test_refusal_carries_result_and_statustext_reason(port: int) -> None:
    def answer(m: Any) -> list[tuple[str, dict[str, Any]]]:
        if m.get_type() == "COMMAND_LONG":
            return [ack(m.command, mav.MAV_RESULT_DENIED), text("PreArm: Battery low")]
        return []

    for link, vehicle in _link_with(port, answer):
        with pytest.raises(CommandRejected) as err:
            link.command(arm_command(), timeout_s=2.0)
        assert err.value.result == "DENIED"
        assert err.value.reason == "PreArm: Battery low"
        assert sum(m.get_type() == "COMMAND_LONG" for m in vehicle.received) == 1


def test_temporary_rejection_is_retried_until_accepted(port: int) -> None:
    tries: list[int] = []

    def answer(m: Any) -> list[tuple[str, dict[str, Any]]]:
        if m.get_type() != "COMMAND_LONG":
            return []
        tries.append(m.confirmation)
        later = mav.MAV_RESULT_TEMPORARILY_REJECTED
        return [ack(m.command, mav.MAV_RESULT_ACCEPTED if len(tries) >= 3 else later)]

    for link, _ in _link_with(port, answer):
        link.command(arm_command(), timeout_s=5.0)
        assert len(tries) == 3


def test_missing_ack_is_resent_then_times_out(port: int) -> None:
    for link, vehicle in _link_with(port, lambda m: []):
        with pytest.raises(CommandTimeout):
            link.command(arm_command(), timeout_s=1.2)
        commands = [m for m in vehicle.received if m.get_type() == "COMMAND_LONG"]
        assert len(commands) >= 2
        assert [m.confirmation for m in commands[:2]] == [0, 1]


def test_velocity_setpoint_is_ned_velocity_only_and_seq_exposed(port: int, tmp_path: Path) -> None:
    tlog = tmp_path / "v.tlog"
    for link, vehicle in _link_with(port, lambda m: [], tlog_path=tlog):
        seqs = [link.send_velocity((1.0, 2.0, 3.0), time_boot_ms=100) for _ in range(3)]
        assert link.last_setpoint_seq == seqs[-1]
        assert seqs[1] == (seqs[0] + 1) % 256
        assert link.poll(0.0) >= 0
        deadline = 200
        while sum(m.get_type() == "SET_POSITION_TARGET_LOCAL_NED" for m in vehicle.received) < 3:
            link.poll(0.01)
            deadline -= 1
            assert deadline > 0
        sp = [m for m in vehicle.received if m.get_type() == "SET_POSITION_TARGET_LOCAL_NED"]
        assert [m.get_seq() for m in sp] == seqs
        assert sp[0].type_mask == VELOCITY_ONLY_TYPE_MASK == 0x0DC7
        assert (sp[0].vx, sp[0].vy, sp[0].vz) == (2.0, 1.0, -3.0)  # north, east, down
        assert sp[0].coordinate_frame == mav.MAV_FRAME_LOCAL_NED
        assert sp[0].target_system == 3
    log = mavutil.mavlink_connection(str(tlog), dialect="common")
    types = set()
    while (msg := log.recv_match()) is not None:
        types.add(msg.get_type())
    log.close()
    assert {"HEARTBEAT", "SET_POSITION_TARGET_LOCAL_NED"} <= types


def test_mode_and_takeoff_encodings_per_personality() -> None:
    px4 = mode_command(Personality.PX4, FlightMode.GUIDED)
    assert px4.params[:3] == (1.0, 6.0, 0.0)  # OFFBOARD main mode 6
    loiter = mode_command(Personality.PX4, FlightMode.HOLD)
    assert loiter.params[1:3] == (4.0, 3.0)  # AUTO.LOITER
    ac = mode_command(Personality.ARDUCOPTER, FlightMode.GUIDED)
    assert ac.params[:2] == (1.0, 4.0)
    assert takeoff_command(Personality.ARDUCOPTER, 10.5).params[6] == 10.5
    assert math.isnan(takeoff_command(Personality.PX4, 10.5).params[6])


def test_split_frames_skips_garbage_and_keeps_boundaries() -> None:
    enc = mav.MAVLink(None, 7, 1)
    a = enc.heartbeat_encode(2, 3, 0, 0, 3).pack(enc)
    b = enc.command_ack_encode(400, 0).pack(enc)
    data = b"\x00\x01" + a + b"\x13" + b + a[:5]
    frames = list(split_frames(data))
    assert [f.msg_id for f in frames] == [0, 77]
    assert data[frames[0].start : frames[0].end] == a
    assert data[frames[1].start : frames[1].end] == b
    assert all(f.system_id == 7 for f in frames)


def test_scan_frames_walks_as_split_frames_and_finds_one_id() -> None:
    v2 = mav.MAVLink(None, 7, 1)
    v1 = mav.MAVLink(None, 9, 1)
    v1.WIRE_PROTOCOL_VERSION = "1.0"
    hb = v2.heartbeat_encode(2, 3, 0, 0, 3).pack(v2)
    signed = bytearray(v2.command_ack_encode(400, 0).pack(v2))
    signed[2] |= 0x01  # flagged signed: 13 signature bytes follow the crc, here a fake
    signed += bytes([0xFE, 0, 0, 7, 1, 0]) + bytes(7)  # v1 heartbeat a walk must step over
    hb1 = v1.heartbeat_encode(2, 3, 0, 0, 3).pack(v1, force_mavlink1=True)
    text_frame = v2.statustext_encode(4, b"\xfd\x09hi").pack(v2)
    data = b"\x00" + hb + bytes(signed) + b"\x13" + hb1 + text_frame + hb + hb[:7]
    count, found = scan_frames(data, mav.MAVLINK_MSG_ID_HEARTBEAT)
    frames = list(split_frames(data))
    assert count == len(frames) == 5
    assert found == [(f.start, f.end, f.system_id) for f in frames if f.msg_id == 0]
    assert [sysid for *_, sysid in found] == [7, 9, 7]
    assert scan_frames(data, mav.MAVLINK_MSG_ID_STATUSTEXT)[1] == [
        (frames[3].start, frames[3].end, 7)
    ]


def test_liveness_poll_decodes_only_this_vehicles_heartbeats(port: int) -> None:
    with MavlinkLink(f"udpin:127.0.0.1:{port}", system_id=3) as link:
        sock = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
        ours, other = mav.MAVLink(None, 3, 1), mav.MAVLink(None, 4, 1)
        quad, apm = mav.MAV_TYPE_QUADROTOR, mav.MAV_AUTOPILOT_ARDUPILOTMEGA

        def send(*frames: bytes) -> None:
            sock.sendto(b"".join(frames), ("127.0.0.1", port))

        send(
            other.heartbeat_encode(quad, apm, 0, 0, 3).pack(other),
            ours.statustext_encode(4, b"not read for liveness").pack(ours),
        )
        assert link.poll(1.0, liveness_only=True) == 2
        assert link.heartbeat is None and link.statustext_count == 0
        send(ours.heartbeat_encode(quad, apm, 0, 0, 3).pack(ours))
        assert link.poll(1.0, liveness_only=True) == 1
        assert link.heartbeat is not None and link.heartbeat.system_id == 3
        assert math.isfinite(link.last_heartbeat_s)
        send(ours.statustext_encode(4, b"read in full").pack(ours))
        link.poll(1.0)
        assert link.statustext_count == 1 and link.frames_in == 4
        sock.close()


def test_velocity_setpoint_frame_is_pymavlinks_frame_byte_for_byte() -> None:
    enc = mav.MAVLink(None, GCS_SYSTEM_ID, GCS_COMPONENT_ID)
    rng = np.random.default_rng(5)
    cases = [(0, 0, (0.0, 0.0, 0.0)), (255, 2**32 + 7, (-0.0, 1e-9, -12.5))]
    cases += [
        (int(rng.integers(256)), int(rng.integers(2**32)), tuple(rng.normal(0.0, 8.0, 3)))
        for _ in range(50)
    ]
    for seq, time_ms, (vn, ve, vd) in cases:
        enc.seq = seq
        target = (int(rng.integers(1, 256)), 1)
        expected = enc.set_position_target_local_ned_encode(
            time_ms & 0xFFFFFFFF, *target, mav.MAV_FRAME_LOCAL_NED, VELOCITY_ONLY_TYPE_MASK,
            0, 0, 0, vn, ve, vd, 0, 0, 0, 0, 0,
        ).pack(enc)  # fmt: skip
        assert velocity_setpoint_frame(seq, time_ms, target, (vn, ve, vd)) == expected
