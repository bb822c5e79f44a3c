"""One MAVLink 2 link to one vehicle: the only ground-side importer of pymavlink.

Written against the MAVLink protocol as ArduPilot Copter and PX4 speak it (see
docs/vehicle-mavlink.md), never against the project's own vehicles: the personality
comes from HEARTBEAT.autopilot, modes go through the contract's mode tables, take-off follows
each stack's own recipe (ArduCopter: GUIDED, arm, NAV_TAKEOFF p7 = relative altitude; PX4: arm,
MIS_TAKEOFF_ALT, NAV_TAKEOFF with p7 NaN, then stream setpoints before OFFBOARD), and velocity
setpoints are SET_POSITION_TARGET_LOCAL_NED with the velocity-only type_mask.

Commands are transactions (`begin`), pumped by whoever owns the loop, so a lockstep stack can
drive them tick by tick; `command` runs one to its end with a wall-clock bound. Only the message
ids the link uses are decoded (see mavframe); every frame goes to the optional tlog, except
SETUP_SIGNING, which carries a key. With a signing key (pymavlink's MAVLink.signing) every frame
sent is signed, and decoded frames must be signed with the key (docs/trust.md).
"""

from __future__ import annotations

import logging
import math
import os
import select
import struct
import time
from collections import deque
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any, BinaryIO

from fastcrc.crc16 import mcrf4xx
from pymavlink.dialects.v20 import common as mavlink2

from trisar_fleet.contract.closing import Closing
from trisar_fleet.contract.errors import ContractError
from trisar_fleet.contract.frames import Vec3, enu_to_ned
from trisar_fleet.contract.personality import FlightMode, Personality, mode_table
from trisar_fleet.contract.signing import (
    SETUP_SIGNING_ID,
    UNSIGNED_ACCEPTED_IDS,
    signing_timestamp,
)
from trisar_gcs.errors import CommandRejected, CommandTimeout, ConnectTimeout, LinkError
from trisar_gcs.links.mavframe import scan_frames, split_frames
from trisar_gcs.links.transport import MavlinkUrl, Transport

logger = logging.getLogger(__name__)

#: SET_POSITION_TARGET_LOCAL_NED type_mask that uses vx, vy, vz only (ArduPilot's 0x0DC7).
VELOCITY_ONLY_TYPE_MASK = 3527
GCS_SYSTEM_ID = 255
GCS_COMPONENT_ID = mavlink2.MAV_COMP_ID_MISSIONPLANNER
AUTOPILOT_COMPONENT_ID = mavlink2.MAV_COMP_ID_AUTOPILOT1
ARM_FORCE_MAGIC = 21196
PX4_TAKEOFF_ALT_PARAM = "MIS_TAKEOFF_ALT"
DEFAULT_ACK_TIMEOUT_S = 0.5
DEFAULT_RETRY_INTERVAL_S = 0.5
STATUSTEXT_GRACE_S = 0.2
_STATUSTEXT_KEEP = 32

_RESULT_NAMES = {
    value: entry.name.removeprefix("MAV_RESULT_")
    for value, entry in mavlink2.enums["MAV_RESULT"].items()
}
_DECODED_IDS = frozenset(
    {
        mavlink2.MAVLINK_MSG_ID_HEARTBEAT,
        mavlink2.MAVLINK_MSG_ID_SYS_STATUS,
        mavlink2.MAVLINK_MSG_ID_COMMAND_ACK,
        mavlink2.MAVLINK_MSG_ID_STATUSTEXT,
        mavlink2.MAVLINK_MSG_ID_PARAM_VALUE,
        mavlink2.MAVLINK_MSG_ID_EXTENDED_SYS_STATE,
        mavlink2.MAVLINK_MSG_ID_POSITION_TARGET_LOCAL_NED,
    }
)
POSITION_TARGET_LOCAL_NED_ID = mavlink2.MAVLINK_MSG_ID_POSITION_TARGET_LOCAL_NED
_HEARTBEAT_ONLY = frozenset({mavlink2.MAVLINK_MSG_ID_HEARTBEAT})

#: Telemetry a bridge folds into fleet-bus samples (besides what the link decodes anyway).
LOCAL_POSITION_NED_ID = mavlink2.MAVLINK_MSG_ID_LOCAL_POSITION_NED
GLOBAL_POSITION_INT_ID = mavlink2.MAVLINK_MSG_ID_GLOBAL_POSITION_INT
TELEMETRY_MSG_IDS = frozenset(
    {
        LOCAL_POSITION_NED_ID,
        GLOBAL_POSITION_INT_ID,
        mavlink2.MAVLINK_MSG_ID_ATTITUDE,
        mavlink2.MAVLINK_MSG_ID_BATTERY_STATUS,
    }
)


@dataclass(frozen=True, slots=True)
class Heartbeat:
    """What the vehicle's last HEARTBEAT said; `mode` is None for a mode the GCS does not fly."""

    system_id: int
    personality: Personality
    custom_mode: int
    mode: FlightMode | None
    armed: bool
    system_status: int


@dataclass(frozen=True, slots=True)
class CommandSpec:
    """One command to send: its id, a name for messages, and its seven parameters.

    With `int_frame` set it goes as COMMAND_INT in that MAV_FRAME, params 5 and 6 being
    latitude and longitude in degrees (sent as degE7, exact to a centimetre where COMMAND_LONG's
    float32 would round to a metre); otherwise as COMMAND_LONG.
    """

    name: str
    command_id: int
    params: tuple[float, float, float, float, float, float, float]
    int_frame: int | None = None


def _spec(name: str, command_id: int, *params: float) -> CommandSpec:
    padded = (*params, *(0.0,) * (7 - len(params)))
    return CommandSpec(name, command_id, padded)  # type: ignore[arg-type]


def arm_command(force: bool = False) -> CommandSpec:
    """MAV_CMD_COMPONENT_ARM_DISARM p1 = 1 (p2 = 21196 forces it)."""
    return _spec("ARM", mavlink2.MAV_CMD_COMPONENT_ARM_DISARM, 1.0, ARM_FORCE_MAGIC if force else 0)


def disarm_command(force: bool = False) -> CommandSpec:
    """MAV_CMD_COMPONENT_ARM_DISARM p1 = 0."""
    force_p2 = ARM_FORCE_MAGIC if force else 0
    return _spec("DISARM", mavlink2.MAV_CMD_COMPONENT_ARM_DISARM, 0.0, force_p2)


def mode_command(personality: Personality, mode: FlightMode) -> CommandSpec:
    """MAV_CMD_DO_SET_MODE: p1 custom-mode flag, p2 custom (ArduCopter) or main mode, p3 PX4 sub."""
    custom = mode_table(personality).custom_mode(mode)
    return custom_mode_command(personality, custom, f"SET_MODE {mode.name}")


def custom_mode_command(personality: Personality, custom: int, name: str) -> CommandSpec:
    """MAV_CMD_DO_SET_MODE of a raw custom_mode (for modes FlightMode does not name, like AUTO)."""
    flag = float(mavlink2.MAV_MODE_FLAG_CUSTOM_MODE_ENABLED)
    if personality is Personality.PX4:
        return _spec(name, mavlink2.MAV_CMD_DO_SET_MODE, flag, (custom >> 16) & 0xFF, custom >> 24)
    return _spec(name, mavlink2.MAV_CMD_DO_SET_MODE, flag, float(custom))


def takeoff_command(personality: Personality, alt_m: float) -> CommandSpec:
    """MAV_CMD_NAV_TAKEOFF: ArduCopter p7 = altitude above home; PX4 p7 NaN (MIS_TAKEOFF_ALT)."""
    if personality is Personality.PX4:
        nan = math.nan
        return _spec("TAKEOFF", mavlink2.MAV_CMD_NAV_TAKEOFF, -1.0, 0.0, 0.0, nan, nan, nan, nan)
    return _spec("TAKEOFF", mavlink2.MAV_CMD_NAV_TAKEOFF, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, alt_m)


def land_command() -> CommandSpec:
    """MAV_CMD_NAV_LAND at the current position."""
    return _spec("LAND", mavlink2.MAV_CMD_NAV_LAND, 0.0, 0.0, 0.0, math.nan, math.nan, math.nan)


def rtl_command() -> CommandSpec:
    """MAV_CMD_NAV_RETURN_TO_LAUNCH."""
    return _spec("RTL", mavlink2.MAV_CMD_NAV_RETURN_TO_LAUNCH)


def message_interval_command(msg_id: int, rate_hz: float) -> CommandSpec:
    """MAV_CMD_SET_MESSAGE_INTERVAL: p2 in microseconds, -1 disables the stream."""
    interval_us = -1.0 if rate_hz <= 0.0 else 1e6 / rate_hz
    return _spec("SET_MESSAGE_INTERVAL", mavlink2.MAV_CMD_SET_MESSAGE_INTERVAL, msg_id, interval_us)


def default_interval_command(msg_id: int) -> CommandSpec:
    """MAV_CMD_SET_MESSAGE_INTERVAL with p2 = 0: the vehicle's default rate again."""
    return _spec("SET_MESSAGE_INTERVAL", mavlink2.MAV_CMD_SET_MESSAGE_INTERVAL, msg_id, 0.0)


class CommandTransaction:
    """One command in flight: resent on a missing ACK, and on TEMPORARILY_REJECTED, until a bound.

    States: pending -> accepted | rejected | timed out. `pump(now_s)` advances it (wall monotonic
    seconds); `check()` raises what a final failure means.
    """

    def __init__(
        self,
        link: MavlinkLink,
        spec: CommandSpec,
        deadline_s: float,
        now_s: float,
        *,
        retry_temporary: bool = True,
        ack_timeout_s: float = DEFAULT_ACK_TIMEOUT_S,
    ) -> None:
        self.spec = spec
        self._retry_temporary = retry_temporary
        self._last_temporary_s: float | None = None
        self._link = link
        self._deadline_s = deadline_s
        self._ack_timeout_s = ack_timeout_s
        self._confirmation = 0
        self._statustexts_at_start = link.statustext_count
        self._rejected: tuple[int, float] | None = None
        self.result: int | None = None
        self.reason = ""
        self._send(now_s)

    def _send(self, now_s: float) -> None:
        self._link.send_command(self.spec, self._confirmation)
        self._sent_at_s = now_s
        self._confirmation = min(self._confirmation + 1, 255)

    @property
    def done(self) -> bool:
        """True once the command is accepted, finally rejected or out of time."""
        return self.result is not None

    def on_ack(self, result: int, now_s: float) -> None:
        """Take one COMMAND_ACK for this command id."""
        if self.done:
            return
        if result == mavlink2.MAV_RESULT_ACCEPTED:
            self.result = result
        elif result == mavlink2.MAV_RESULT_IN_PROGRESS:
            self._sent_at_s = now_s + 2.5  # a final ack must follow; give it 3 s as MAVSDK does
        elif (
            result == mavlink2.MAV_RESULT_TEMPORARILY_REJECTED
            and self._retry_temporary
            and now_s + DEFAULT_RETRY_INTERVAL_S < self._deadline_s
        ):
            self._last_temporary_s = now_s
            self._sent_at_s = now_s - self._ack_timeout_s + DEFAULT_RETRY_INTERVAL_S
        else:
            self._rejected = (result, now_s)

    def pump(self, now_s: float) -> None:
        """Resend if due, finish a rejection once its STATUSTEXT had time to arrive."""
        if self.done:
            return
        if self._rejected is not None:
            texts = self._link.statustexts_since(self._statustexts_at_start)
            if texts or now_s - self._rejected[1] >= STATUSTEXT_GRACE_S:
                self.result = self._rejected[0]
                self.reason = texts[-1] if texts else ""
            return
        if now_s >= self._deadline_s:
            if self._last_temporary_s is not None:  # it kept saying "not now"
                self._rejected = (mavlink2.MAV_RESULT_TEMPORARILY_REJECTED, now_s)
            else:
                self.result = -1
            return
        if now_s - self._sent_at_s >= self._ack_timeout_s:
            self._send(now_s)

    def check(self) -> None:
        """Raise CommandRejected or CommandTimeout unless the command was accepted."""
        if self.result == mavlink2.MAV_RESULT_ACCEPTED:
            return
        sysid = self._link.system_id
        if self.result == -1:
            raise CommandTimeout(
                f"vehicle {sysid}: {self.spec.name}: no COMMAND_ACK in time"
                f"{self._link.signing_hint()}"
            )
        if self.result is None:
            raise LinkError(f"vehicle {sysid}: {self.spec.name} still pending")
        result = _RESULT_NAMES.get(self.result, str(self.result))
        raise CommandRejected(f"{self.spec.name} (vehicle {sysid})", result, self.reason)


class _Writer:
    """The file pymavlink's MAVLink object writes packed messages to: socket plus tlog."""

    def __init__(self, link: MavlinkLink) -> None:
        self._link = link

    def write(self, buf: bytes | bytearray) -> None:
        self._link._transmit(bytes(buf))


class MavlinkLink(Closing):
    """A ground station's link to one vehicle (system id learnt from its first heartbeat).

    Not thread-safe: one owner calls poll/begin/send. Context manager; `close()` ends it.
    """

    def __init__(
        self,
        url: str,
        *,
        system_id: int | None = None,
        tlog_path: Path | None = None,
        on_message: Callable[[Any], None] | None = None,
        extra_msg_ids: frozenset[int] = frozenset(),
        signing_key: bytes | None = None,
    ) -> None:
        self.url = MavlinkUrl.parse(url)
        self.system_id = system_id
        self._transport = Transport(self.url)
        self._mav = mavlink2.MAVLink(_Writer(self), GCS_SYSTEM_ID, GCS_COMPONENT_ID)
        self._mav.robust_parsing = True
        if signing_key is not None:
            self._sign_with(signing_key)
        self._tlog: BinaryIO | None = open(tlog_path, "wb") if tlog_path else None  # noqa: SIM115
        self._extra_msg_ids = extra_msg_ids
        self._decoded = _DECODED_IDS | extra_msg_ids
        self._on_message = on_message
        self._residual = b""
        self.heartbeat: Heartbeat | None = None
        self.last_heartbeat_s = -math.inf
        self.prearm_ok = False  # SYS_STATUS health has MAV_SYS_STATUS_PREARM_CHECK
        self.sys_status_seen = False
        self.landed_state: int | None = None
        self.params: dict[str, float] = {}
        self._statustexts: deque[str] = deque(maxlen=_STATUSTEXT_KEEP)
        self.statustext_count = 0
        self._transactions: dict[int, CommandTransaction] = {}
        self.last_setpoint_seq: int | None = None
        # What the vehicle says it flies (POSITION_TARGET_LOCAL_NED): (vn, ve, vd m/s, when).
        self.target_echo: tuple[float, float, float, float] | None = None
        self.frames_in = 0
        self.frames_bad = 0
        self.frames_unsigned = 0  # decoded frames refused for a missing or wrong signature
        self.heard_signed = False  # a signed frame came in while this link holds no key
        self._listeners: dict[int, list[Callable[[Any], None]]] = {}
        self._next_heartbeat_s = -math.inf
        # Called while a blocking call waits here, so the owner can keep its other links alive:
        # a command retried over a lossy radio must not starve the others of GCS heartbeats.
        self.while_waiting: Callable[[], None] | None = None
        self._severed = False  # chaos: the link carries nothing either way (sever)

    def _sign_with(self, secret: bytes) -> None:
        """Sign every frame from now on and accept only frames signed with the same key.

        The link id is this process's id modulo 256, so two ground stations (say `trisar gcs`
        and `trisar mission`) talking to one vehicle sign separate streams, whose timestamps
        the vehicle checks separately.
        """
        signing = self._mav.signing
        signing.secret_key = bytes(secret)
        signing.sign_outgoing = True
        signing.link_id = os.getpid() & 0xFF
        signing.timestamp = signing_timestamp()
        signing.allow_unsigned_callback = lambda _mav, msg_id: msg_id in UNSIGNED_ACCEPTED_IDS

    # -- receiving -------------------------------------------------------------------------

    def fileno(self) -> int:
        """Return the socket's descriptor, for waiting on several links with select."""
        return self._transport.fileno()

    def poll(self, timeout_s: float = 0.0, *, liveness_only: bool = False) -> int:
        """Read all waiting datagrams, waiting up to timeout_s for the first; return frames read.

        `liveness_only` decodes HEARTBEATs alone (every frame still goes to the tlog): for a
        loop that only needs to know the vehicle lives, as a mission's setpoint stream does,
        while nothing waits for an ack, a text or a parameter.
        """
        if timeout_s > 0.0 and not self._transport.wait_readable(timeout_s):
            return 0
        decoded = _HEARTBEAT_ONLY if liveness_only else self._decoded
        count = 0
        while (data := self._transport.receive()) is not None:
            if not self._severed:
                count += self._take(data, decoded)
        return count

    def _take(self, data: bytes, decoded: frozenset[int] | None = None) -> int:
        decoded = self._decoded if decoded is None else decoded
        if decoded is _HEARTBEAT_ONLY and self._tlog is None and not self._transport.stream:
            return self._take_heartbeats(data)
        if self._transport.stream:
            data = self._residual + data
        end = 0
        count = 0
        now_s = time.monotonic()
        for frame in split_frames(data):
            end = frame.end
            count += 1
            raw = data[frame.start : frame.end]
            if frame.msg_id != SETUP_SIGNING_ID:  # a key never reaches the tlog
                self._log(raw)
            if self.system_id is not None and frame.system_id != self.system_id:
                continue
            if frame.msg_id in decoded:
                self._dispatch(raw, now_s)
        if self._transport.stream:
            self._residual = data[end:][-280:]
        self.frames_in += count
        return count

    def _take_heartbeats(self, data: bytes) -> int:
        """Decode only this vehicle's HEARTBEATs of a datagram (no tlog to feed)."""
        count, heartbeats = scan_frames(data, mavlink2.MAVLINK_MSG_ID_HEARTBEAT)
        if heartbeats:
            now_s = time.monotonic()
            for start, end, sysid in heartbeats:
                if self.system_id is None or sysid == self.system_id:
                    self._dispatch(data[start:end], now_s)
        self.frames_in += count
        return count

    def _dispatch(self, raw: bytes, now_s: float) -> None:
        if raw[0] == 0xFD and raw[2] & 0x01 and self._mav.signing.secret_key is None:
            self._warn_signed()
        try:
            msg = self._mav.decode(bytearray(raw))
        except (mavlink2.MAVError, struct.error) as exc:
            if isinstance(exc, mavlink2.MAVError) and exc.message == "Invalid signature":
                self.frames_unsigned += 1
            else:
                self.frames_bad += 1
            logger.debug("vehicle %s: undecodable frame dropped: %s", self.system_id, exc)
            return
        msg_id = msg.get_msgId()
        if msg_id == mavlink2.MAVLINK_MSG_ID_HEARTBEAT:
            self._on_heartbeat(msg, now_s)
        elif msg_id == mavlink2.MAVLINK_MSG_ID_COMMAND_ACK:
            txn = self._transactions.get(msg.command)
            if txn is not None:
                txn.on_ack(msg.result, now_s)
        elif msg_id == mavlink2.MAVLINK_MSG_ID_STATUSTEXT:
            text = msg.text.rstrip("\x00") if isinstance(msg.text, str) else str(msg.text)
            self._statustexts.append(text)
            self.statustext_count += 1
            logger.info("vehicle %s says: %s", self.system_id, text)
        elif msg_id == mavlink2.MAVLINK_MSG_ID_SYS_STATUS:
            # MAVSDK's is_armable reads the health bit alone; ArduPilot also sets it in present.
            self.sys_status_seen = True
            self.prearm_ok = bool(
                msg.onboard_control_sensors_health & mavlink2.MAV_SYS_STATUS_PREARM_CHECK
            )
        elif msg_id == mavlink2.MAVLINK_MSG_ID_EXTENDED_SYS_STATE:
            self.landed_state = msg.landed_state
        elif msg_id == mavlink2.MAVLINK_MSG_ID_POSITION_TARGET_LOCAL_NED:
            self.target_echo = (msg.vx, msg.vy, msg.vz, now_s)
        elif msg_id == mavlink2.MAVLINK_MSG_ID_PARAM_VALUE:
            name = msg.param_id.rstrip("\x00") if isinstance(msg.param_id, str) else ""
            self.params[name] = float(msg.param_value)
        if self._on_message is not None:
            self._on_message(msg)
        for listener in self._listeners.get(msg_id, ()):
            listener(msg)

    def signing_hint(self) -> str:
        """What to add to "no answer": the vehicle signs, so it refuses this unkeyed link."""
        if not self.heard_signed:
            return ""
        return (
            "; the vehicle signs its frames and refuses unsigned ones: pass its key with "
            "--signing-key FILE (docs/trust.md)"
        )

    def _warn_signed(self) -> None:
        if not self.heard_signed:
            self.heard_signed = True
            logger.warning(
                "link %s: the vehicle signs its frames; without --signing-key it will refuse "
                "every command (docs/trust.md)",
                self.url,
            )

    def subscribe(
        self, msg_ids: frozenset[int], listener: Callable[[Any], None]
    ) -> Callable[[], None]:
        """Decode these message ids too and hand each to listener; return the unsubscriber.

        For calls that need telemetry only while they run (mission transfers, goto waits), so
        a link that streams setpoints decodes no more than it did.
        """
        for msg_id in msg_ids:
            self._listeners.setdefault(msg_id, []).append(listener)
        self._decoded = self._decoded | msg_ids

        def unsubscribe() -> None:
            for msg_id in msg_ids:
                listeners = self._listeners.get(msg_id, [])
                if listener in listeners:
                    listeners.remove(listener)
                if not listeners:
                    self._listeners.pop(msg_id, None)
            self._decoded = _DECODED_IDS | self._extra_msg_ids | frozenset(self._listeners)

        return unsubscribe

    def _on_heartbeat(self, msg: Any, now_s: float) -> None:
        if msg.type == mavlink2.MAV_TYPE_GCS or msg.get_srcComponent() != AUTOPILOT_COMPONENT_ID:
            return
        sysid = msg.get_srcSystem()
        if self.system_id is None:
            self.system_id = sysid
            logger.info("link %s: vehicle has system id %d", self.url, sysid)
        personality = Personality.from_mav_autopilot(msg.autopilot)
        table = mode_table(personality)
        try:
            mode: FlightMode | None = table.decode(msg.custom_mode)
        except ContractError:  # a mode the GCS does not fly (ACRO, CIRCLE, ...)
            mode = None
        self.heartbeat = Heartbeat(
            system_id=sysid,
            personality=personality,
            custom_mode=msg.custom_mode,
            mode=mode,
            armed=bool(msg.base_mode & mavlink2.MAV_MODE_FLAG_SAFETY_ARMED),
            system_status=msg.system_status,
        )
        self.last_heartbeat_s = now_s

    def forget_vehicle_state(self) -> None:
        """Drop what telemetry said (pre-arm, landed, params), as after the vehicle rebooted.

        For a simulated fleet reset: the next SYS_STATUS tells afresh whether it may arm.
        """
        self.prearm_ok = False
        self.sys_status_seen = False
        self.landed_state = None
        self.params.clear()

    def statustexts_since(self, count: int) -> list[str]:
        """Return the STATUSTEXTs received after the first `count` (those still kept)."""
        fresh = self.statustext_count - count
        return list(self._statustexts)[-fresh:] if fresh > 0 else []

    def wait_heartbeat(self, timeout_s: float) -> Heartbeat:
        """Block until the vehicle's first heartbeat; raise ConnectTimeout after timeout_s."""
        deadline = time.monotonic() + timeout_s
        next_hello = time.monotonic()
        while self.heartbeat is None:
            now = time.monotonic()
            remaining = deadline - now
            if remaining <= 0.0:
                why = (
                    f"; {self.frames_unsigned} frame(s) refused for their signature "
                    "(is --signing-key the vehicle's key?)"
                    if self.frames_unsigned
                    else ""
                )
                raise ConnectTimeout(f"no HEARTBEAT on {self.url} within {timeout_s:.1f} s{why}")
            if self.url.scheme != "udpin" and now >= next_hello:  # let the vehicle learn of us
                self.send_heartbeat()
                next_hello = now + 1.0
            self.poll(min(remaining, 0.1))
        return self.heartbeat

    @property
    def personality(self) -> Personality:
        """The flight stack the vehicle presents; raise LinkError before its first heartbeat."""
        if self.heartbeat is None:
            raise LinkError(f"link {self.url}: no heartbeat yet")
        return self.heartbeat.personality

    # -- sending ---------------------------------------------------------------------------

    def sever(self) -> None:
        """Cut the link both ways for good, as a radio gone out of range: nothing is sent and
        what arrives is dropped unread (study chaos, docs/trust.md#chaos)."""
        self._severed = True

    def _transmit(self, buf: bytes) -> None:
        if self._severed:
            return
        self._transport.send(buf)
        if self._tlog is not None and not _is_setup_signing(buf):
            self._log(buf)

    def _log(self, raw: bytes) -> None:
        if self._tlog is not None:
            self._tlog.write(struct.pack(">Q", time.time_ns() // 1000))
            self._tlog.write(raw)

    def _target(self) -> int:
        if self.system_id is None:
            raise LinkError(f"link {self.url}: no vehicle heard yet")
        return self.system_id

    def send_heartbeat(self) -> None:
        """Send the GCS heartbeat the vehicle's GCS-loss failsafe watches (1 Hz is customary)."""
        self._mav.heartbeat_send(
            mavlink2.MAV_TYPE_GCS, mavlink2.MAV_AUTOPILOT_INVALID, 0, 0, mavlink2.MAV_STATE_ACTIVE
        )

    def keep_alive(self) -> None:
        """Send the GCS heartbeat if a second has passed since the last (for blocking calls)."""
        now_s = time.monotonic()
        if now_s >= self._next_heartbeat_s:
            self.send_heartbeat()
            self._next_heartbeat_s = now_s + 1.0

    @property
    def mav(self) -> Any:
        """Return the pymavlink encoder whose *_send methods go out (and to the tlog) here."""
        return self._mav

    def send_command(self, spec: CommandSpec, confirmation: int = 0) -> None:
        """Send one COMMAND_LONG or COMMAND_INT (no wait); `begin` is what waits for its ACK."""
        if spec.int_frame is None:
            self._mav.command_long_send(
                self._target(), AUTOPILOT_COMPONENT_ID, spec.command_id, confirmation, *spec.params
            )
            return
        p = spec.params
        self._mav.command_int_send(
            self._target(),
            AUTOPILOT_COMPONENT_ID,
            spec.int_frame,
            spec.command_id,
            0,  # current: unused
            0,  # autocontinue: unused
            *p[:4],
            round(p[4] * 1e7) if math.isfinite(p[4]) else 0,
            round(p[5] * 1e7) if math.isfinite(p[5]) else 0,
            p[6],
        )

    def send_velocity(self, vel_enu_m_s: Vec3, time_boot_ms: int = 0) -> int:
        """Send a velocity-only SET_POSITION_TARGET_LOCAL_NED; return its MAVLink header seq.

        Unsigned, the frame is packed here in one go (velocity_setpoint_frame, the same bytes
        as pymavlink's): a fleet's setpoints go out every step, one per vehicle.
        """
        vn, ve, vd = enu_to_ned(vel_enu_m_s)
        mav = self._mav
        seq = mav.seq
        if not mav.signing.sign_outgoing:
            target = (self._target(), AUTOPILOT_COMPONENT_ID)
            frame = velocity_setpoint_frame(seq, time_boot_ms, target, (vn, ve, vd))
            self._transmit(frame)
            mav.seq = (seq + 1) % 256
            mav.total_packets_sent += 1
            mav.total_bytes_sent += len(frame)
            self.last_setpoint_seq = seq
            return seq
        mav.set_position_target_local_ned_send(
            time_boot_ms & 0xFFFFFFFF,
            self._target(),
            AUTOPILOT_COMPONENT_ID,
            mavlink2.MAV_FRAME_LOCAL_NED,
            VELOCITY_ONLY_TYPE_MASK,
            0.0,
            0.0,
            0.0,
            vn,
            ve,
            vd,
            0.0,
            0.0,
            0.0,
            0.0,
            0.0,
        )
        self.last_setpoint_seq = seq
        return seq

    def send_param_set(self, name: str, value: float) -> None:
        """Send PARAM_SET of a REAL32 parameter (no wait); see set_param."""
        self.params.pop(name, None)
        self._mav.param_set_send(
            self._target(),
            AUTOPILOT_COMPONENT_ID,
            name.encode(),
            value,
            mavlink2.MAV_PARAM_TYPE_REAL32,
        )

    # -- waiting ---------------------------------------------------------------------------

    def begin(
        self, spec: CommandSpec, timeout_s: float = 5.0, *, retry_temporary: bool = True
    ) -> CommandTransaction:
        """Start a command transaction; the caller polls the link and pumps it (or uses run).

        retry_temporary=False ends it at the first TEMPORARILY_REJECTED: a lockstep vehicle's
        state cannot change before the next tick, so its caller retries after ticking.
        """
        now_s = time.monotonic()
        txn = CommandTransaction(
            self, spec, now_s + timeout_s, now_s, retry_temporary=retry_temporary
        )
        self._transactions[spec.command_id] = txn
        return txn

    def run(self, txn: CommandTransaction) -> None:
        """Drive a transaction to its end; raise CommandRejected or CommandTimeout on failure."""
        while not txn.done:
            self.poll(0.02)
            txn.pump(time.monotonic())
            if self.while_waiting is not None:
                self.while_waiting()
        txn.check()

    def command(
        self, spec: CommandSpec, timeout_s: float = 5.0, *, retry_temporary: bool = True
    ) -> None:
        """Send a command and wait for its acceptance (blocking, bounded by timeout_s)."""
        self.run(self.begin(spec, timeout_s, retry_temporary=retry_temporary))

    def set_param(self, name: str, value: float, timeout_s: float = 3.0) -> None:
        """Set a REAL32 parameter and wait for the PARAM_VALUE echo, resending every 0.5 s."""
        deadline = time.monotonic() + timeout_s
        while time.monotonic() < deadline:
            self.send_param_set(name, value)
            resend_at = min(deadline, time.monotonic() + DEFAULT_RETRY_INTERVAL_S)
            while name not in self.params and (left := resend_at - time.monotonic()) > 0.0:
                self.poll(left)
            if name in self.params:
                if not math.isclose(self.params[name], value, rel_tol=1e-6, abs_tol=1e-6):
                    raise CommandRejected(
                        f"PARAM_SET {name}", "DENIED", f"vehicle kept {self.params[name]}"
                    )
                return
        raise CommandTimeout(f"vehicle {self.system_id}: PARAM_SET {name}: no PARAM_VALUE in time")

    def close(self) -> None:
        """Close the socket and the tlog."""
        self._transport.close()
        if self._tlog is not None:
            self._tlog.close()
            self._tlog = None


_SETPOINT_ID = mavlink2.MAVLINK_MSG_ID_SET_POSITION_TARGET_LOCAL_NED
_SETPOINT_CRC_EXTRA = bytes([mavlink2.MAVLink_set_position_target_local_ned_message.crc_extra])
# The header (magic, len, incompat 0, compat 0, seq, sysid, compid, msgid low 16 and high 8 bits),
# then time_boot_ms, x, y, z (0), vx, vy, vz, afx, afy, afz, yaw, yaw_rate (0), type_mask,
# target system, target component, frame: pymavlink's wire order (largest fields first). The
# zeros are pad bytes ("x"), the bytes of 0.0: fewer arguments make the pack cheaper.
_SETPOINT_FRAME = struct.Struct("<BBxxBBBHBI12xfff20xHBBB")
_SETPOINT_PAYLOAD_LEN = _SETPOINT_FRAME.size - 10
_LOCAL_NED = mavlink2.MAV_FRAME_LOCAL_NED


def velocity_setpoint_frame(
    seq: int, time_boot_ms: int, target: tuple[int, int], vel_ned_m_s: Vec3
) -> bytes:
    """Return the unsigned MAVLink 2 frame of a velocity-only SET_POSITION_TARGET_LOCAL_NED
    from the ground station (the bytes pymavlink would pack; its last payload byte, the frame
    LOCAL_NED = 1, is never zero, so the payload is never truncated); target is (system,
    component). One struct pack and fastcrc's CRC called directly (pymavlink's x25crc wraps the
    same function in an object): a fleet sends one of these per vehicle every step."""
    vn, ve, vd = vel_ned_m_s
    body = _SETPOINT_FRAME.pack(
        0xFD,
        _SETPOINT_PAYLOAD_LEN,
        seq,
        GCS_SYSTEM_ID,
        GCS_COMPONENT_ID,
        _SETPOINT_ID & 0xFFFF,
        _SETPOINT_ID >> 16,
        time_boot_ms & 0xFFFFFFFF,
        vn,
        ve,
        vd,
        VELOCITY_ONLY_TYPE_MASK,
        *target,
        _LOCAL_NED,
    )
    crc = mcrf4xx(body[1:] + _SETPOINT_CRC_EXTRA)  # from len to the payload's end, then extra
    return body + crc.to_bytes(2, "little")


def poll_links(links: Sequence[MavlinkLink], *, liveness_only: bool = False) -> None:
    """Read every link that has bytes waiting, found by one poll over all their sockets.

    A fleet of a hundred links mostly has a few idle ones; asking the kernel once which are
    readable costs less than a failed read on each (and, unlike select, takes any descriptor).
    """
    poller = select.poll()
    by_fd = {}
    for link in links:
        fd = link.fileno()
        by_fd[fd] = link
        poller.register(fd, select.POLLIN)
    for fd, _ in poller.poll(0):
        by_fd[fd].poll(liveness_only=liveness_only)


def _is_setup_signing(frame: bytes) -> bool:
    """Return True for a MAVLink 2 SETUP_SIGNING frame (its key must not reach a tlog)."""
    header = next(split_frames(frame), None)
    return header is not None and header.msg_id == SETUP_SIGNING_ID
