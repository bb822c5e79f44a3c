"""Serial links: DEVICE,BAUD parsing on both sides, and frames that straddle serial reads."""

from __future__ import annotations

import pytest
from pymavlink.dialects.v20 import ardupilotmega as mavlink2

from trisar_fleet.contract.serial_port import parse_serial
from trisar_fleet.mavlink.codec import FrameParser, LinkCounters
from trisar_gcs.errors import LinkError
from trisar_gcs.links.transport import MavlinkUrl


def test_device_and_baud_parse_as_pymavlink_names_them() -> None:
    assert parse_serial("/dev/ttyUSB0,57600") == ("/dev/ttyUSB0", 57600)
    url = MavlinkUrl.parse("/dev/ttyACM0,115200")
    assert (url.scheme, url.host, url.port, str(url)) == (
        "serial",
        "/dev/ttyACM0",
        115200,
        "/dev/ttyACM0,115200",
    )
    for bad, why in (("/dev/ttyUSB0", "DEVICE,BAUD"), ("/dev/x,12345", "baud 12345")):
        with pytest.raises(ValueError, match=why):
            parse_serial(bad)
    with pytest.raises(LinkError, match="baud"):
        MavlinkUrl.parse("/dev/x,300")


def test_a_stream_parser_joins_frames_split_across_reads() -> None:
    mav = mavlink2.MAVLink(None, srcSystem=255, srcComponent=190)
    frames = b"".join(
        bytes(mav.command_long_encode(1, 1, 400 + k, 0, 1, 0, 0, 0, 0, 0, 0).pack(mav))
        for k in range(3)
    )
    counters = LinkCounters()
    parser = FrameParser(counters, stream=True)
    got = [
        m.command for chunk in (frames[:7], frames[7:50], frames[50:]) for m in parser.parse(chunk)
    ]
    assert got == [400, 401, 402]
    assert counters.dropped == 0
