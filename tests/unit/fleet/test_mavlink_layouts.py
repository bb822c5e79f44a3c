"""Pre-built frame layouts pack exactly the bytes pymavlink packs, frame for frame."""

from __future__ import annotations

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
            state = STATES[0]._replace(sim_time_s=k * 0.1)
            if use_fields:
                writer.send_fields(msg_id, b.fields(msg_id, state))
            else:
                writer.send(b.build(msg_id, state))
        streams.append(out)
    assert streams[0] == streams[1]
    assert [f[4] for f in streams[0]] == [(250 + k) % 256 for k in range(12)]
    assert all(bool(f[2] & mavlink2.MAVLINK_IFLAG_SIGNED) == signed for f in streams[0])


def _messages() -> list[mavlink2.MAVLink_message]:
    """Messages a ground station sends, flat ones and some with arrays or strings."""
    return [
        mavlink2.MAVLink_heartbeat_message(6, 8, 0, 0, 0, 3),
        mavlink2.MAVLink_set_position_target_local_ned_message(
            17, 1, 1, 1, 3527, 0.0, 0.0, 0.0, 1.5, -0.25, 0.125, 0.0, 0.0, 0.0, 0.0, 0.0
        ),
        mavlink2.MAVLink_set_position_target_global_int_message(
            9, 2, 1, 6, 3576, -353632610, 1491652300, 15.5, 0, 0, 0, 0, 0, 0, 0.7, 0
        ),
        mavlink2.MAVLink_command_long_message(1, 1, 400, 0, 1.0, 0, 0, 0, 0, 0, float("nan")),
        mavlink2.MAVLink_command_int_message(1, 1, 6, 192, 0, 0, -1, 1, 0, 0, 5, -7, 14.0),
        mavlink2.MAVLink_set_mode_message(1, 1, 4),
        mavlink2.MAVLink_rc_channels_override_message(1, 1, 1500, 1600, 1000, 0, 0, 0, 0, 0),
        mavlink2.MAVLink_manual_control_message(1, 100, -200, 500, 50, 0),
        mavlink2.MAVLink_param_set_message(1, 1, b"ATT_P", 6.5, 9),
        mavlink2.MAVLink_setup_signing_message(1, 1, bytes(range(32)), 5),
    ]


def _header(msg: mavlink2.MAVLink_message) -> dict[str, object]:
    fields = {k: v for k, v in vars(msg).items() if k != "_header"}
    return {**fields, "_header": vars(msg._header)}


@pytest.mark.parametrize("msg", _messages(), ids=lambda m: m.get_type())
def test_layout_decodes_what_pymavlink_decodes_or_leaves_it_to_pymavlink(msg) -> None:
    sender = mavlink2.MAVLink(None, srcSystem=255, srcComponent=190)
    sender.seq = 200
    frame = bytearray(msg.pack(sender))
    want = mavlink2.MAVLink(None).decode(bytearray(frame))
    got = LAYOUTS[msg.get_msgId()].decode(bytearray(frame))
    if any(type(msg).array_lengths):
        assert got is None
        return
    assert got is not None and type(got) is type(want)
    assert repr(_header(got)) == repr(_header(want))  # repr: NaN fields compare equal


def test_layout_leaves_a_bad_crc_to_pymavlink() -> None:
    msg = _messages()[1]
    frame = bytearray(msg.pack(mavlink2.MAVLink(None, srcSystem=255, srcComponent=190)))
    frame[-1] ^= 0xFF
    assert LAYOUTS[msg.get_msgId()].decode(frame) is None
