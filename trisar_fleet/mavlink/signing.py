"""The vehicle's MAVLink 2 signing state, on pymavlink's own signing (MAVLink.signing).

One `LinkSigning` is shared by the link's parser and writer, as ArduPilot shares one signing
state between its channels: frames sent are signed with the key and the timestamp (pymavlink
adds one per frame; `catch_up` moves it to the wall clock, as ArduPilot does from GPS time), and
frames received must carry a correct signature newer than the last of their (link id, system,
component) stream, or, for a stream not seen yet, no more than a minute older than our clock.
`SigningMAVLink` changes two things about pymavlink's check: a frame it rejects never moves its
stream's timestamp on (pymavlink records the timestamp before comparing signatures, so one
forged frame stamped far ahead would lock the real sender out), and the rejection says why.
SETUP_SIGNING sets or clears the key (docs/trust.md); with no key every frame is accepted.
"""

from __future__ import annotations

import logging

from pymavlink.dialects.v20 import ardupilotmega as mavlink2

from trisar_fleet.contract.signing import (
    UNSIGNED_ACCEPTED_IDS,
    disables_signing,
    signing_timestamp,
)

logger = logging.getLogger(__name__)

INVALID_SIGNATURE = "Invalid signature"  # pymavlink's MAVError text for a refused frame
UNSIGNED = "unsigned"
BAD_SIGNATURE = "bad_signature"
REPLAYED = "replayed"
NEW_STREAM_MAX_AGE = 60 * 100_000  # a new stream may start up to a minute behind our clock
_STAMP_SLICE = slice(-12, -6)


class SigningMAVLink(mavlink2.MAVLink):
    """pymavlink's codec with a signature check that leaves streams alone when it refuses."""

    _verdict = UNSIGNED

    def decode(self, msgbuf: bytearray) -> mavlink2.MAVLink_message:
        """Decode as pymavlink does; a refused frame's error names why (see FrameParser)."""
        self._verdict = UNSIGNED
        try:
            return super().decode(msgbuf)
        except mavlink2.MAVError as exc:
            if exc.message != INVALID_SIGNATURE:
                raise
            raise mavlink2.MAVError(f"{INVALID_SIGNATURE}: {self._verdict}") from None

    def check_signature(self, msgbuf: bytearray, srcSystem: int, srcComponent: int) -> bool:  # noqa: N803 (pymavlink's names)
        """Return pymavlink's verdict; a refused frame leaves its stream's timestamp as it was."""
        streams = self.signing.stream_timestamps
        stream = (msgbuf[-13], srcSystem, srcComponent)
        last = streams.get(stream)
        if super().check_signature(msgbuf, srcSystem, srcComponent):
            return True
        stamp = int.from_bytes(msgbuf[_STAMP_SLICE], "little")
        if last is None:
            streams.pop(stream, None)
            stale = stamp + NEW_STREAM_MAX_AGE < self.signing.timestamp
        else:
            streams[stream] = last
            stale = stamp <= last
        self._verdict = REPLAYED if stale else BAD_SIGNATURE
        return False


class LinkSigning:
    """The key and clock of one vehicle link; `attach` shares them with pymavlink codecs."""

    def __init__(self, secret: bytes | None = None, link_id: int = 0) -> None:
        self.state = mavlink2.MAVLinkSigning()
        self.state.link_id = link_id
        self.state.allow_unsigned_callback = _accept_unsigned
        self.set_key(secret, signing_timestamp() if secret else 0)

    @property
    def enabled(self) -> bool:
        """Return True while a key is set (frames are then signed and checked)."""
        return self.state.secret_key is not None

    def attach(self, *mavs: mavlink2.MAVLink) -> None:
        """Make these codecs sign and check with this state."""
        for mav in mavs:
            mav.signing = self.state

    def set_key(self, secret: bytes | None, initial_timestamp: int) -> None:
        """Use a new key from now on (None, or SETUP_SIGNING's all-zero form, turns signing off).

        Streams seen under the old key are forgotten, as ArduPilot forgets them on a new key.
        """
        state = self.state
        state.stream_timestamps.clear()
        if secret is None or disables_signing(secret, initial_timestamp):
            state.secret_key = None
            state.sign_outgoing = False
            state.timestamp = 0
            return
        state.secret_key = bytes(secret)
        state.sign_outgoing = True
        state.timestamp = max(initial_timestamp, signing_timestamp())

    def catch_up(self) -> None:
        """Move the timestamp up to the wall clock, so it never falls behind real time."""
        if self.enabled:
            self.state.timestamp = max(self.state.timestamp, signing_timestamp())


def _accept_unsigned(mav: mavlink2.MAVLink, msg_id: int) -> bool:
    """ArduPilot's exceptions: a radio's own status messages pass unsigned."""
    return msg_id in UNSIGNED_ACCEPTED_IDS
