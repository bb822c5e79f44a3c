"""Split datagrams into MAVLink frames and read their headers, without decoding payloads.

A link's reader sees every telemetry message a vehicle streams (tens per second of sim time, so
hundreds per wall second in lockstep); decoding them all in Python would cost more than the control
step. This module reads only the header of each frame, so the link decodes just the few message
ids it uses. Pure: no sockets, no pymavlink.

MAVLink 2 frame: 0xFD, len, incompat, compat, seq, sysid, compid, msgid (3 bytes little endian),
payload, crc (2), signature (13, if incompat bit 0). MAVLink 1 frame: 0xFE, len, seq, sysid,
compid, msgid, payload, crc (2).
"""

from __future__ import annotations

from collections.abc import Iterator
from dataclasses import dataclass

MAGIC_V2 = 0xFD
MAGIC_V1 = 0xFE
_HEADER_V2 = 10
_HEADER_V1 = 6
_CRC = 2
_SIGNATURE = 13
_SIGNED = 0x01


@dataclass(frozen=True, slots=True)
class FrameHeader:
    """Where one frame sits in a datagram and whom it is from."""

    start: int
    end: int
    seq: int
    system_id: int
    component_id: int
    msg_id: int


def split_frames(data: bytes) -> Iterator[FrameHeader]:
    """Yield the header of every complete frame in data; bytes that start no frame are skipped.

    A truncated trailing frame is not yielded (the caller counts what `dropped_bytes` says).
    """
    i = 0
    n = len(data)
    while i < n:
        magic = data[i]
        if magic == MAGIC_V2 and i + _HEADER_V2 <= n:
            length = data[i + 1]
            end = i + _HEADER_V2 + length + _CRC
            if data[i + 2] & _SIGNED:
                end += _SIGNATURE
            if end > n:
                return
            msg_id = data[i + 7] | (data[i + 8] << 8) | (data[i + 9] << 16)
            yield FrameHeader(i, end, data[i + 4], data[i + 5], data[i + 6], msg_id)
            i = end
        elif magic == MAGIC_V1 and i + _HEADER_V1 <= n:
            end = i + _HEADER_V1 + data[i + 1] + _CRC
            if end > n:
                return
            yield FrameHeader(i, end, data[i + 2], data[i + 3], data[i + 4], data[i + 5])
            i = end
        else:
            i += 1


def scan_frames(data: bytes, msg_id: int) -> tuple[int, list[tuple[int, int, int]]]:
    """Return (complete frames in data, (start, end, system id) of those with msg_id).

    The same walk as split_frames, header arithmetic only: a liveness read looks for one id in
    every datagram a vehicle streams, and building a FrameHeader per frame cost it four times
    as much as the walk.
    """
    found: list[tuple[int, int, int]] = []
    count = 0
    i = 0
    n = len(data)
    while i < n:
        magic = data[i]
        if magic == MAGIC_V2 and i + _HEADER_V2 <= n:
            end = i + _HEADER_V2 + data[i + 1] + _CRC + (_SIGNATURE if data[i + 2] & _SIGNED else 0)
            if end > n:
                break
            if data[i + 7] | (data[i + 8] << 8) | (data[i + 9] << 16) == msg_id:
                found.append((i, end, data[i + 5]))
        elif magic == MAGIC_V1 and i + _HEADER_V1 <= n:
            end = i + _HEADER_V1 + data[i + 1] + _CRC
            if end > n:
                break
            if data[i + 5] == msg_id:
                found.append((i, end, data[i + 3]))
        else:
            i += 1
            continue
        count += 1
        i = end
    return count, found
