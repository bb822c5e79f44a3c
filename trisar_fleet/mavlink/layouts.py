"""Pre-built MAVLink 2 frame layouts: a telemetry frame packed from its fields, no message object.

pymavlink builds a message object per frame and packs it through several layers (header object,
per-call version checks, buffer copies): about three quarters of what one streamed message costs
the drone. A `FrameLayout` is built once per message id from the dialect's own definition (field
order on the wire, array lengths, extension defaults, CRC_EXTRA), so a frame is one struct.pack
of the values in wire order, MAVLink 2's trailing-zero truncation, the header and the
CRC-16/MCRF4XX over header, payload and CRC_EXTRA (fastcrc, as pymavlink itself uses). The bytes
are exactly what pymavlink packs for the same fields and sequence number
(tests/unit/fleet/test_mavlink_layouts.py). Unsigned frames only: FrameWriter packs signed ones
through pymavlink, which signs them.

The other way, `decode` builds the message of an unsigned MAVLink 2 frame of a message without
arrays or strings (setpoints, heartbeats, commands) as pymavlink's decode does, without its
per-field loops; anything else (a bad CRC included) is left to pymavlink, which reports it.
"""

from __future__ import annotations

import inspect
import struct
from collections.abc import Callable, Sequence
from operator import itemgetter
from typing import Any

from fastcrc import crc16
from pymavlink.dialects.v20 import ardupilotmega as mavlink2

_HEADER = struct.Struct("<BBBBBBHB")  # after the magic byte: what the CRC covers first
_MAGIC_V2 = bytes([mavlink2.PROTOCOL_MARKER_V2])
_CRC = struct.Struct("<H")
_CRC_INIT = 0xFFFF


class FrameLayout:
    """How one message id goes on the wire; `frame(args, ...)` packs a whole MAVLink 2 frame.

    `args` are the message's fields in pymavlink's constructor order (what `*_encode` takes);
    trailing extension fields may be left out and take the dialect's defaults.
    """

    def __init__(self, msg_id: int) -> None:
        cls = mavlink2.mavlink_map[msg_id]
        self.msg_id = msg_id
        self._crc_extra = bytes([cls.crc_extra])
        self._struct = struct.Struct(cls.unpacker.format)
        params = list(inspect.signature(cls.__init__).parameters.values())[1:]
        self._defaults = tuple(p.default for p in params)
        self._required = sum(p.default is inspect.Parameter.empty for p in params)
        order = [cls.fieldnames.index(name) for name in cls.ordered_fieldnames]
        self._wire_order: Callable[[Sequence[Any]], Sequence[Any]] = (
            itemgetter(*order) if len(order) > 1 else lambda args: (args[order[0]],)
        )
        self._arrays = tuple(  # wire positions of the numeric arrays, which pack element-wise
            i
            for i in reversed(range(len(order)))
            if cls.array_lengths[i] and cls.fieldtypes[order[i]] != "char"
        )
        self._cls = cls
        self._flat = not any(cls.array_lengths)  # unpacked values are the fields, reordered
        self._fields_of: Callable[[Sequence[Any]], Sequence[Any]] = (
            itemgetter(*cls.orders) if len(cls.orders) > 1 else lambda values: (values[0],)
        )

    def payload(self, args: Sequence[Any]) -> bytes:
        """Return the untruncated payload of these fields."""
        if len(args) < len(self._defaults):
            if len(args) < self._required:
                raise TypeError(f"message {self.msg_id}: {len(args)} fields given")
            args = (*args, *self._defaults[len(args) :])
        values = self._wire_order(args)
        if self._arrays:
            values = list(values)
            for i in self._arrays:  # last first: splicing one leaves the earlier positions
                values[i : i + 1] = values[i]
        return self._struct.pack(*values)

    def frame(self, args: Sequence[Any], seq: int, sysid: int, compid: int) -> bytes:
        """Return the MAVLink 2 frame (unsigned) carrying these fields."""
        payload = self.payload(args).rstrip(b"\x00") or b"\x00"  # MAVLink 2 truncation
        msg_id = self.msg_id
        body = (
            _HEADER.pack(len(payload), 0, 0, seq, sysid, compid, msg_id & 0xFFFF, msg_id >> 16)
            + payload
        )
        return _MAGIC_V2 + body + _CRC.pack(self._checksum(body))

    def _checksum(self, body: bytes | bytearray) -> int:
        """Return MAVLink's CRC of a frame's header and payload (the magic byte excluded)."""
        return crc16.mcrf4xx(body + self._crc_extra, _CRC_INIT)

    def decode(self, frame: bytearray) -> mavlink2.MAVLink_message | None:
        """Return the message of one whole unsigned MAVLink 2 frame of this id, as pymavlink's
        decode builds it; None when pymavlink must decode it (arrays, strings, a bad CRC).
        """
        if not self._flat:
            return None
        crc = frame[-2] | frame[-1] << 8
        if self._checksum(frame[1:-2]) != crc:
            return None
        size = self._struct.size
        payload = frame[mavlink2.HEADER_LEN_V2 : -2]
        if len(payload) < size:  # MAVLink 2 truncated the trailing zeros
            payload.extend(bytes(size - len(payload)))
        msg = self._cls(*self._fields_of(self._struct.unpack(payload[:size])))
        msg._signed = False
        msg._msgbuf = frame
        msg._payload = frame[6:-2]  # pymavlink's own slice, for MAVLink 1 and 2 alike
        msg._crc = crc
        msg._header = mavlink2.MAVLink_header(
            self.msg_id, frame[2], frame[3], frame[1], frame[4], frame[5], frame[6]
        )
        return msg


class FrameLayouts(dict[int, FrameLayout]):
    """The layouts of a link, built the first time each message id is sent.

    A dict whose `__missing__` builds: a lookup of a built layout is the dict's own, no call.
    """

    def __missing__(self, msg_id: int) -> FrameLayout:
        layout = self[msg_id] = FrameLayout(msg_id)
        return layout


LAYOUTS = FrameLayouts()
"""One table for the process: a layout depends on the dialect only, not on the vehicle."""
