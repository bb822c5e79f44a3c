"""Frame parsing per datagram: clean frames decoded, everything else counted, nothing raised."""

from __future__ import annotations

import numpy as np
from pymavlink.dialects.v20 import ardupilotmega as mavlink2

from trisar_fleet.mavlink.codec import FrameParser, FrameWriter, LinkCounters


def _frame() -> bytes:
    mav = mavlink2.MAVLink(None, srcSystem=255, srcComponent=190)
    return bytes(mav.command_long_encode(1, 1, 400, 0, 1, 0, 0, 0, 0, 0, 0).pack(mav))


def test_clean_frames_and_two_in_one_datagram() -> None:
    c = LinkCounters()
    p = FrameParser(c)
    assert [m.command for m in p.parse(_frame())] == [400]
    assert len(p.parse(_frame() + _frame())) == 2
    assert c.messages == 3 and c.dropped == 0


def test_truncated_frame_never_joins_the_next_datagram() -> None:
    c = LinkCounters()
    p = FrameParser(c)
    f = _frame()
    assert p.parse(f[:10]) == []
    assert p.parse(f[10:]) == []  # the tail alone is garbage, not the rest of a frame
    assert c.truncated == 1 and c.bad_prefix == 1 and c.messages == 0


def test_bad_crc_and_random_bytes_are_counted() -> None:
    c = LinkCounters()
    p = FrameParser(c)
    f = bytearray(_frame())
    f[-1] ^= 0xFF
    assert p.parse(bytes(f)) == []
    assert c.bad_frames == 1
    rng = np.random.default_rng(1)
    for _ in range(2000):
        data = bytearray(rng.bytes(int(rng.integers(0, 120))))
        if data and rng.random() < 0.5:
            data[0] = 0xFD
        p.parse(bytes(data))
    assert c.datagrams == 2001 and c.dropped >= 1000


def test_writer_counts_and_sequences() -> None:
    out: list[bytes] = []
    c = LinkCounters()
    w = FrameWriter(7, out.append, c)
    for _ in range(3):
        w.send(w.mav.heartbeat_encode(2, 3, 0, 0, 3))
    msgs = [FrameParser(LinkCounters()).parse(b)[0] for b in out]
    assert [m.get_seq() for m in msgs] == [0, 1, 2]
    assert all(m.get_srcSystem() == 7 and m.get_srcComponent() == 1 for m in msgs)
    assert c.sent == 3
