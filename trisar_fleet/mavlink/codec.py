"""MAVLink 2 framing for the vehicle: parse one datagram at a time, pack outgoing messages, count.

The only place on the vehicle side that builds pymavlink's codec objects. It imports the MAVLink 2
``ardupilotmega`` dialect module explicitly (no MAVLINK20 environment variable) and parses each UDP
datagram on its own, so a truncated frame never joins the next datagram, and drops at once a
datagram that does not start with a MAVLink magic byte (senders put whole frames in datagrams).
Everything that is not a clean frame is counted in LinkCounters and dropped; nothing here raises
on bad input. With a signing key (signing.py) parser and writer share one signing state: frames
go out signed, and a frame refused for its signature is counted as unsigned, bad_signature or
replayed.
"""

from __future__ import annotations

import logging
import struct
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import Any

from pymavlink.dialects.v20 import ardupilotmega as mavlink2

from trisar_fleet.mavlink.layouts import LAYOUTS
from trisar_fleet.mavlink.signing import INVALID_SIGNATURE, LinkSigning, SigningMAVLink

logger = logging.getLogger(__name__)

MAV_COMP_ID_AUTOPILOT1 = mavlink2.MAV_COMP_ID_AUTOPILOT1
MAX_DATAGRAM_BYTES = 2048

Message = mavlink2.MAVLink_message
_MAGICS = frozenset({mavlink2.PROTOCOL_MARKER_V1, mavlink2.PROTOCOL_MARKER_V2})
_NOT_CLEAN = (mavlink2.MAVLink_bad_data, mavlink2.MAVLink_unknown)


SEQ_MODULUS = 256
"""MAVLink header sequence numbers count modulo 256 per sender."""


def seq_at_or_after(seq: int, ref: int) -> bool:
    """Return True when header seq `seq` is `ref` or sent after it (modulo 256).

    A sender's seq grows by one per message and wraps at 256, so "later" means less than half
    the circle ahead: (seq - ref) mod 256 < 128. Only meaningful for two numbers of one sender
    fewer than 128 messages apart.
    """
    return (seq - ref) % SEQ_MODULUS < SEQ_MODULUS // 2


@dataclass(slots=True)
class LinkCounters:
    """What arrived on the link and what was dropped, since the process started.

    Attributes:
        datagrams: UDP datagrams received.
        messages: clean frames decoded.
        bad_frames: frames with a bad CRC, length, flags or payload.
        bad_prefix: runs of bytes that were not the start of a frame.
        truncated: datagrams ending in an incomplete frame.
        unknown_ids: clean frames of a message id the dialect does not know.
        other_target: messages addressed to another system or component.
        invalid_values: messages refused for their values (NaN setpoints, bad params, ...).
        unsupported: messages understood but not acted on (e.g. position-only setpoints).
        unsigned: unsigned frames refused by a signed link.
        bad_signature: signed frames whose signature is not the key's.
        replayed: correctly signed frames whose timestamp is not fresh (replays, stale streams).
        sent: messages this vehicle sent.
    """

    datagrams: int = 0
    messages: int = 0
    bad_frames: int = 0
    bad_prefix: int = 0
    truncated: int = 0
    unknown_ids: int = 0
    other_target: int = 0
    invalid_values: int = 0
    unsupported: int = 0
    unsigned: int = 0
    bad_signature: int = 0
    replayed: int = 0
    sent: int = 0

    @property
    def dropped(self) -> int:
        """Return how many inputs (frames or byte runs) were dropped for any reason."""
        return (
            self.bad_frames
            + self.bad_prefix
            + self.truncated
            + self.unknown_ids
            + self.other_target
            + self.invalid_values
            + self.unsupported
            + self.unsigned
            + self.bad_signature
            + self.replayed
        )

    def as_dict(self) -> dict[str, int]:
        """Return the counters (plus `dropped`) as a plain mapping for logs and the stats key."""
        out = {name: getattr(self, name) for name in self.__slots__}  # asdict deep-copies
        out["dropped"] = self.dropped
        return out


class FrameParser:
    """Decode MAVLink 1/2 frames from independent datagrams, counting whatever is not clean."""

    def __init__(
        self, counters: LinkCounters, signing: LinkSigning | None = None, *, stream: bool = False
    ) -> None:
        self._stream = stream  # a serial line: frames straddle reads, the parser keeps state
        self._mav = SigningMAVLink(None)
        self._mav.robust_parsing = True
        self._counters = counters
        if signing is not None:
            signing.attach(self._mav)

    def parse(self, datagram: bytes) -> list[Message]:
        """Return the clean messages of one datagram; count and drop everything else."""
        counters = self._counters
        counters.datagrams += 1
        if not self._stream and (not datagram or datagram[0] not in _MAGICS):
            counters.bad_prefix += 1  # a datagram starts with a frame
            return []
        try:
            whole = self._whole_frame(datagram)
            if whole is not None and not isinstance(whole, _NOT_CLEAN):
                counters.messages += 1  # the common datagram: none of the byte-wise parser's work
                return [whole]
            msgs = [whole] if whole is not None else self._parse_buffer(datagram)
        except (mavlink2.MAVError, struct.error, ValueError, IndexError, TypeError) as exc:
            counters.bad_frames += 1
            logger.debug("dropped an unparsable datagram: %s", exc)
            return []
        out: list[Message] = []
        for msg in msgs:
            if isinstance(msg, mavlink2.MAVLink_bad_data):
                if msg.reason == "Bad prefix":
                    counters.bad_prefix += 1
                elif msg.reason.startswith(INVALID_SIGNATURE):
                    verdict = msg.reason.rpartition(": ")[2]  # signing.py's verdicts name counters
                    setattr(counters, verdict, getattr(counters, verdict) + 1)
                else:
                    counters.bad_frames += 1
            elif isinstance(msg, mavlink2.MAVLink_unknown):
                counters.unknown_ids += 1
            else:
                out.append(msg)
        counters.messages += len(out)
        return out

    def _parse_buffer(self, datagram: bytes) -> list[Message]:
        """Run pymavlink's byte-wise parser; a datagram starts it afresh, a stream goes on."""
        mav = self._mav
        if self._stream:
            return mav.parse_buffer(datagram) or []
        mav.buf = bytearray()
        mav.buf_index = 0
        mav.expected_length = mavlink2.HEADER_LEN_V1 + 2
        msgs = mav.parse_buffer(datagram) or []
        if mav.buf_len() > 0:
            self._counters.truncated += 1
        return msgs

    def _whole_frame(self, datagram: bytes) -> Message | None:
        """Decode a datagram that is exactly one unsigned frame on an unsigned link; else None.

        The common datagram (a setpoint, a heartbeat) skips pymavlink's byte-wise parser, with
        the bookkeeping that parser does: about 40% of a parse is that parser's own machinery.
        A MAVLink 2 frame without arrays or strings is decoded by its layout (layouts.py), the
        same message without pymavlink's per-field loops; other frames by pymavlink's decode.
        Anything else goes the whole way.
        """
        mav = self._mav
        if self._stream or mav.signing.secret_key is not None or len(datagram) < 3:
            return None
        if datagram[0] == mavlink2.PROTOCOL_MARKER_V2:
            if datagram[2] != 0:  # signed, or flags pymavlink refuses
                return None
            header_len = mavlink2.HEADER_LEN_V2
        else:
            header_len = mavlink2.HEADER_LEN_V1
        if len(datagram) != datagram[1] + header_len + 2:
            return None
        mav.total_bytes_received += len(datagram)
        mav.total_packets_received += 1
        frame = bytearray(datagram)
        if header_len == mavlink2.HEADER_LEN_V2:
            msg_id = frame[7] | frame[8] << 8 | frame[9] << 16
            msg = LAYOUTS[msg_id].decode(frame) if msg_id in mavlink2.mavlink_map else None
            if msg is not None:
                return msg
        try:
            return mav.decode(frame)
        except mavlink2.MAVError as reason:
            mav.total_receive_errors += 1
            return mavlink2.MAVLink_bad_data(frame, reason.message)


class FrameWriter:
    """Pack messages from this vehicle (sysid, compid 1) and hand the bytes to `sink`.

    `send_fields` packs telemetry from its fields with the pre-built layouts (layouts.py), the
    same bytes pymavlink would write; a signed link sends through pymavlink, which signs.
    """

    def __init__(
        self,
        system_id: int,
        sink: Callable[[bytes], None],
        counters: LinkCounters,
        signing: LinkSigning | None = None,
    ):
        self._sink = sink
        self._counters = counters
        self.mav = mavlink2.MAVLink(self, srcSystem=system_id, srcComponent=MAV_COMP_ID_AUTOPILOT1)
        if signing is not None:
            signing.attach(self.mav)

    def write(self, buf: bytes) -> None:
        """File protocol pymavlink's MAVLink.send writes to."""
        self._sink(bytes(buf))

    def send(self, msg: Message) -> None:
        """Pack and emit one message with the next sequence number."""
        self.mav.send(msg)
        self._counters.sent += 1

    def send_fields(self, msg_id: int, fields: Sequence[Any]) -> None:
        """Pack and emit message `msg_id` from its fields (pymavlink's constructor order)."""
        mav = self.mav
        if mav.signing.sign_outgoing:
            self.send(mavlink2.mavlink_map[msg_id](*fields))
            return
        self._sink(LAYOUTS[msg_id].frame(fields, mav.seq, mav.srcSystem, mav.srcComponent))
        mav.seq = (mav.seq + 1) % 256
        self._counters.sent += 1
