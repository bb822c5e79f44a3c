"""Pre-built frame layouts pack exactly the bytes pymavlink packs, frame for frame."""

from __future__ import annotations

from dataclasses import replace

import pytest
from pymavlink.dialects.v20 import ardupilotmega as mavlink2

from tests.unit.fleet.test_mavlink_messages import _builder, _state
from trisar_fleet.contract.personality import FlightMode, Personality
from trisar_fleet.mavlink import schedule as ids
from trisar_fleet.mavlink.codec import FrameWriter, LinkCounters
from trisar_fleet.mavlink.layouts import LAYOUTS
from trisar_fleet.mavlink.signing import LinkSigning
from trisar_fleet.vehicle.types import NavStatus

BUILT_IDS = sorted({*ids.ARDUCOPTER_RATES_HZ, ids.AUTOPILOT_VERSION})
STATES = (
    _state(),
    _state(armed=False, landed=True, ready_to_arm=True, mode=FlightMode.MANUAL),
    _state(pos_enu_m=(0.0, 0.0, 0.0), vel_enu_m_s=(0.0, 0.0, 0.0), sim_time_s=0.0),
    _state(battery_pct=0.0, mode=FlightMode.LAND),
)


def _pymavlink_frame(msg: mavlink2.MAVLink_message, seq: int, sysid: int) -> bytes:
    mav = mavlink2.MAVLink(None, srcSystem=sysid, srcComponent=1)
    mav.seq = seq
    return bytes(msg.pack(mav))


@pytest.mark.parametrize("personality", list(Personality))
@pytest.mark.parametrize("msg_id", BUILT_IDS)
def test_every_built_message_packs_as_pymavlink_does(personality, msg_id: int) -> None:
    b = _builder(personality)
    for k, state in enumerate(STATES):
        for nav in (None, NavStatus((30.0, -12.5, 15.0), (0.0, 0.0, 10.0), 2, 5, 2)):
            if nav is not None:
                b.nav = nav
            b.target_ned = ((1.5, -0.25, 0.0), 0.7 if k % 2 else float("nan"))
            fields = b.fields(msg_id, state)
            seq, sysid = (k * 97 + msg_id) % 256, 1 + k * 60
            want = _pymavlink_frame(mavlink2.mavlink_map[msg_id](*fields), seq, sysid)
            assert LAYOUTS[msg_id].frame(fields, seq, sysid, 1) == want, (msg_id, k, nav)


def test_trailing_zeros_truncate_as_mavlink2_says_and_extensions_default() -> None:
    zero = LAYOUTS[ids.EXTENDED_SYS_STATE].frame((0, 0), 0, 1, 1)
    assert zero[1] == 1  # payload length: all zeros keep one byte
    assert zero == _pymavlink_frame(mavlink2.MAVLink_extended_sys_state_message(0, 0), 0, 1)
    short = (5, 3, 1, 2, 3, 4, 5, 6, 7, 8)  # GPS_RAW_INT without its extension fields
    full = (*short, 9, 10, 11, 12, 13, 14)
    for fields in (short, full):
        want = _pymavlink_frame(mavlink2.MAVLink_gps_raw_int_message(*fields), 7, 2)
        assert LAYOUTS[ids.GPS_RAW_INT].frame(fields, 7, 2, 1) == want


@pytest.mark.parametrize("signed", [False, True])
def test_writer_sends_the_same_stream_as_pymavlink_signed_or_not(signed: bool) -> None:
    """Same sequence numbers and bytes through FrameWriter.send_fields and .send, across the
    seq wrap; a signed link goes through pymavlink, so its frames carry signatures."""
    key = bytes(range(32)) if signed else None
    b = _builder(Personality.ARDUCOPTER)
    streams: list[list[bytes]] = []
    for use_fields in (True, False):
        out: list[bytes] = []
        signing = LinkSigning(key)
        signing.state.timestamp = 1_000_000  # both runs sign with the same stamps
        writer = FrameWriter(3, out.append, LinkCounters(), signing)
        writer.mav.seq = 250
        for k in range(12):
            msg_id = BUILT_IDS[k % len(BUILT_IDS)]
            state = replace(STATES[0], sim_time_s=k * 0.1)
            if use_fields:
                writer.send_fields(msg_id, b.fields(msg_id, state))
            else:
                writer.send(b.build(msg_id, state))
        streams.append(out)
    assert streams[0] == streams[1]
    assert [f[4] for f in streams[0]] == [(250 + k) % 256 for k in range(12)]
    assert all(bool(f[2] & mavlink2.MAVLINK_IFLAG_SIGNED) == signed for f in streams[0])
