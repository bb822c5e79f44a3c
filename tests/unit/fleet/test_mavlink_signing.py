"""Vehicle-side MAVLink 2 signing: what a keyed parser accepts, refuses and counts; key files."""

from __future__ import annotations

import argparse
from pathlib import Path

import pytest
from pymavlink.dialects.v20 import ardupilotmega as mavlink2

from trisar_fleet.contract.signing import (
    SigningKeyError,
    read_signing_key,
    signing_key_arg,
    signing_timestamp,
)
from trisar_fleet.mavlink.codec import FrameParser, FrameWriter, LinkCounters
from trisar_fleet.mavlink.signing import LinkSigning

KEY = bytes(range(32))
OTHER_KEY = bytes(32 - i for i in range(32))


def _client(key: bytes | None, timestamp: int | None = None, link_id: int = 3) -> mavlink2.MAVLink:
    mav = mavlink2.MAVLink(None, srcSystem=255, srcComponent=190)
    if key is not None:
        mav.signing.secret_key = key
        mav.signing.sign_outgoing = True
        mav.signing.link_id = link_id
        mav.signing.timestamp = signing_timestamp() if timestamp is None else timestamp
    return mav


def _arm(mav: mavlink2.MAVLink) -> bytes:
    return bytes(mav.command_long_encode(1, 1, 400, 0, 1, 0, 0, 0, 0, 0, 0).pack(mav))


def _radio_status(mav: mavlink2.MAVLink) -> bytes:
    return bytes(mav.radio_status_encode(200, 190, 90, 80, 70, 0, 0).pack(mav))


def _keyed() -> tuple[FrameParser, LinkCounters, LinkSigning]:
    counters = LinkCounters()
    signing = LinkSigning(KEY)
    return FrameParser(counters, signing), counters, signing


def test_signed_frames_pass_and_unsigned_ones_are_counted() -> None:
    parser, c, _ = _keyed()
    signed = _client(KEY)
    assert [m.command for m in parser.parse(_arm(signed))] == [400]
    assert parser.parse(_arm(_client(None))) == []
    assert (c.messages, c.unsigned, c.dropped) == (1, 1, 1)


def test_wrong_key_is_refused_and_does_not_lock_out_the_real_sender() -> None:
    parser, c, _ = _keyed()
    now = signing_timestamp()
    forged = _client(OTHER_KEY, timestamp=now + 10**9)  # far ahead: would poison pymavlink's check
    assert parser.parse(_arm(forged)) == []
    assert c.bad_signature == 1
    assert len(parser.parse(_arm(_client(KEY, timestamp=now)))) == 1


def test_replayed_and_stale_frames_are_refused() -> None:
    parser, c, _ = _keyed()
    client = _client(KEY)
    frame = _arm(client)
    assert len(parser.parse(frame)) == 1
    assert parser.parse(frame) == []  # the same timestamp again
    assert len(parser.parse(_arm(client))) == 1  # the next one is fresh
    stale = _client(KEY, timestamp=signing_timestamp() - 2 * 60 * 100_000, link_id=9)
    assert parser.parse(_arm(stale)) == []  # a new stream two minutes behind our clock
    assert (c.replayed, c.messages) == (2, 2)


def test_radio_status_passes_unsigned_as_on_ardupilot() -> None:
    parser, c, _ = _keyed()
    assert [m.get_type() for m in parser.parse(_radio_status(_client(None)))] == ["RADIO_STATUS"]
    assert c.unsigned == 0


def test_writer_signs_with_the_shared_state_and_a_key_change_takes_over() -> None:
    parser, c, signing = _keyed()
    out: list[bytes] = []
    writer = FrameWriter(1, out.append, LinkCounters(), signing)
    writer.send(writer.mav.heartbeat_encode(2, 3, 0, 0, 4))
    assert out[0][2] & 0x01, "outgoing frame not signed"
    reader = _client(None)
    reader.signing.secret_key = KEY
    assert reader.decode(bytearray(out[0])).get_type() == "HEARTBEAT"
    signing.set_key(OTHER_KEY, signing_timestamp())
    assert parser.parse(_arm(_client(KEY))) == [] and c.bad_signature == 1
    assert len(parser.parse(_arm(_client(OTHER_KEY)))) == 1
    signing.set_key(bytes(32), 0)  # SETUP_SIGNING's "off"
    assert not signing.enabled and len(parser.parse(_arm(_client(None)))) == 1


def test_key_files(tmp_path: Path) -> None:
    good = tmp_path / "key"
    good.write_text(KEY.hex() + "\n")
    assert read_signing_key(good).secret == KEY and str(read_signing_key(good)) == str(good)
    for text, why in (("ab" * 31, "62 characters"), ("zz" * 32, "not hex"), ("", "0 characters")):
        bad = tmp_path / "bad"
        bad.write_text(text)
        with pytest.raises(SigningKeyError, match=why):
            read_signing_key(bad)
    with pytest.raises(argparse.ArgumentTypeError, match="No such file"):
        signing_key_arg(str(tmp_path / "missing"))
