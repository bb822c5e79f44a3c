"""COMMAND_LONG / COMMAND_INT and SET_MODE: one MAV_RESULT per command, and why if refused.

Each handler asks the vehicle and turns its Accepted / Refused outcome into MAV_RESULT ACCEPTED,
TEMPORARILY_REJECTED or DENIED (docs/vehicle-mavlink.md#commands). Repeats are safe because the
vehicle's commands are idempotent. The personality decides mode numbering, how NAV_TAKEOFF's
altitude is read (ArduCopter: param 7 above home; PX4: param 7 AMSL, NaN meaning MIS_TAKEOFF_ALT)
and PX4's OFFBOARD gate. The endpoint sends the ACK, the STATUSTEXT and any message a command asked
for. Goto and mission commands, which need COMMAND_INT's frame, are `goto.GotoCommands`.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Protocol, cast

from pymavlink.dialects.v20 import ardupilotmega as mavlink2

from trisar_fleet.contract.errors import ContractError
from trisar_fleet.contract.frames import GeodeticOrigin
from trisar_fleet.contract.personality import FlightMode, ModeTable, Personality, px4_custom_mode
from trisar_fleet.mavlink import schedule as ids
from trisar_fleet.mavlink.goto import GotoCommands, GotoVehicle
from trisar_fleet.mavlink.offboard import OffboardWatch
from trisar_fleet.mavlink.schedule import TelemetrySchedule
from trisar_fleet.vehicle.types import Accepted, CommandOutcome, Refused, VehicleState

ACCEPTED = mavlink2.MAV_RESULT_ACCEPTED
TEMPORARILY_REJECTED = mavlink2.MAV_RESULT_TEMPORARILY_REJECTED
DENIED = mavlink2.MAV_RESULT_DENIED
UNSUPPORTED = mavlink2.MAV_RESULT_UNSUPPORTED
FAILED = mavlink2.MAV_RESULT_FAILED

FORCE_MAGIC = 21196
CMD_NAV_RETURN_TO_LAUNCH = 20
CMD_NAV_LAND = 21
CMD_NAV_TAKEOFF = 22
CMD_DO_SET_MODE = 176
CMD_COMPONENT_ARM_DISARM = 400
CMD_SET_MESSAGE_INTERVAL = 511
CMD_REQUEST_MESSAGE = 512
CMD_REQUEST_AUTOPILOT_CAPABILITIES = 520
CMD_PREFLIGHT_CALIBRATION = 241
CMD_PREFLIGHT_REBOOT_SHUTDOWN = 246
CMD_DO_SEND_BANNER = 42428


class CommandedVehicle(Protocol):
    """The part of the Vehicle the command handlers drive."""

    def state(self) -> VehicleState: ...
    def arm(self, force: bool = False) -> CommandOutcome: ...
    def disarm(self, force: bool = False) -> CommandOutcome: ...
    def set_mode(self, mode: FlightMode) -> CommandOutcome: ...
    def takeoff(self, alt_m: float) -> CommandOutcome: ...
    def land(self) -> CommandOutcome: ...
    def rtl(self) -> CommandOutcome: ...


@dataclass(frozen=True, slots=True)
class Reply:
    """The final result of one command, the reason for a refusal, and messages to send once."""

    result: int
    reason: str = ""
    send_once: tuple[int, ...] = field(default=())


def reply_of(outcome: CommandOutcome) -> Reply:
    """Map a vehicle outcome to MAV_RESULT (temporary refusals may succeed when retried)."""
    if isinstance(outcome, Accepted):
        return Reply(ACCEPTED)
    assert isinstance(outcome, Refused)
    return Reply(TEMPORARILY_REJECTED if outcome.temporary else DENIED, outcome.reason)


@dataclass(slots=True)
class CommandContext:
    """What the handlers need besides the vehicle: identity, streams, PX4 offboard state."""

    personality: Personality
    modes: ModeTable
    origin: GeodeticOrigin
    schedule: TelemetrySchedule
    offboard: OffboardWatch
    can_build: Callable[[int], bool]
    default_takeoff_alt_m: Callable[[], float]
    on_guided: Callable[[], None]
    # Commands handled outside this module (reboot, calibration): command id -> handler.
    extra_handlers: dict[int, Callable[[tuple[float, ...], float], Reply]] = field(
        default_factory=dict
    )


class Commander:
    """Runs commands against the vehicle; `command(...)` returns exactly one Reply."""

    def __init__(self, vehicle: CommandedVehicle, ctx: CommandContext) -> None:
        self._vehicle = vehicle
        self._ctx = ctx
        self._goto = GotoCommands(cast(GotoVehicle, vehicle), ctx.personality, ctx.origin)
        self._handlers: dict[int, Callable[[tuple[float, ...], float], Reply]] = {
            CMD_COMPONENT_ARM_DISARM: self._arm_disarm,
            CMD_DO_SET_MODE: self._do_set_mode,
            CMD_NAV_TAKEOFF: self._takeoff,
            CMD_NAV_LAND: lambda p, now: reply_of(self._vehicle.land()),
            CMD_NAV_RETURN_TO_LAUNCH: lambda p, now: reply_of(self._vehicle.rtl()),
            CMD_SET_MESSAGE_INTERVAL: self._set_message_interval,
            CMD_REQUEST_MESSAGE: self._request_message,
            CMD_REQUEST_AUTOPILOT_CAPABILITIES: self._request_capabilities,
            **ctx.extra_handlers,
        }

    def command(
        self, command: int, params: tuple[float, ...], now_s: float, frame: int | None = None
    ) -> Reply:
        """Handle one command with its seven params (COMMAND_INT x/y as floats, z as p7).

        frame: COMMAND_INT's coordinate frame; None for COMMAND_LONG.
        """
        geo = self._goto.handlers.get(command)
        if geo is not None:
            return reply_of(geo(params, frame))
        handler = self._handlers.get(command)
        if handler is None:
            return Reply(UNSUPPORTED)
        return handler(params, now_s)

    @property
    def goto(self) -> GotoCommands:
        """Return the goto handlers (the endpoint's guided goto converts positions with them)."""
        return self._goto

    def set_mode(self, base_mode: int, custom_mode: int, now_s: float) -> Reply:
        """Handle a mode request (DO_SET_MODE or the SET_MODE message) by custom_mode."""
        if not base_mode & mavlink2.MAV_MODE_FLAG_CUSTOM_MODE_ENABLED:
            return Reply(DENIED, "Mode change needs MAV_MODE_FLAG_CUSTOM_MODE_ENABLED")
        try:
            mode = self._ctx.modes.decode(custom_mode)
        except ContractError:
            return Reply(DENIED, f"Mode {self._mode_name(custom_mode)} not available")
        if mode is FlightMode.TAKEOFF:
            return reply_of(self._vehicle.takeoff(self._ctx.default_takeoff_alt_m()))
        px4 = self._ctx.personality is Personality.PX4
        if mode is FlightMode.GUIDED and px4 and not self._ctx.offboard.streaming(now_s):
            return Reply(TEMPORARILY_REJECTED, "Offboard: stream setpoints > 2 Hz for > 1 s first")
        reply = reply_of(self._vehicle.set_mode(mode))
        if reply.result == ACCEPTED and mode is FlightMode.GUIDED:
            self._ctx.on_guided()
        return reply

    def _mode_name(self, custom_mode: int) -> str:
        """Return the autopilot's name of a mode, from ArduCopter's enum if we do not fly it."""
        name = self._ctx.modes.name(custom_mode)
        entry = mavlink2.enums["COPTER_MODE"].get(custom_mode)
        if name.startswith("Mode(") and self._ctx.personality is Personality.ARDUCOPTER and entry:
            return entry.name.removeprefix("COPTER_MODE_")
        return name

    def _arm_disarm(self, p: tuple[float, ...], now_s: float) -> Reply:
        force = int(p[1]) == FORCE_MAGIC if math.isfinite(p[1]) else False
        if p[0] == 1.0:
            return reply_of(self._vehicle.arm(force=force))
        if p[0] == 0.0:
            return reply_of(self._vehicle.disarm(force=force))
        return Reply(DENIED, f"Arm: param1 {p[0]} is neither 1 (arm) nor 0 (disarm)")

    def _do_set_mode(self, p: tuple[float, ...], now_s: float) -> Reply:
        if not all(math.isfinite(x) and 0 <= x < 2**31 for x in p[:2]):
            return Reply(DENIED, "Mode: bad parameters")
        base, main = int(p[0]), int(p[1])
        if self._ctx.personality is Personality.PX4:
            sub = int(p[2]) if math.isfinite(p[2]) and 0 <= p[2] < 256 else 0
            return self.set_mode(base, px4_custom_mode(main, sub), now_s)
        return self.set_mode(base, main, now_s)

    def _takeoff(self, p: tuple[float, ...], now_s: float) -> Reply:
        alt = p[6]
        if self._ctx.personality is Personality.PX4:
            if math.isnan(alt):
                alt_rel = self._ctx.default_takeoff_alt_m()
            else:
                home_amsl = self._ctx.origin.alt_m + self._vehicle.state().home_enu_m[2]
                alt_rel = alt - home_amsl
        else:
            alt_rel = alt if math.isfinite(alt) and alt > 0 else self._ctx.default_takeoff_alt_m()
        if not math.isfinite(alt_rel) or alt_rel <= 0.0:
            return Reply(DENIED, f"Takeoff: altitude {alt} is not above home")
        if self._ctx.personality is Personality.ARDUCOPTER:
            mode = self._vehicle.state().mode
            if mode not in (FlightMode.GUIDED, FlightMode.TAKEOFF):
                return Reply(DENIED, "Takeoff: switch to GUIDED first")
        return reply_of(self._vehicle.takeoff(alt_rel))

    def _set_message_interval(self, p: tuple[float, ...], now_s: float) -> Reply:
        if not math.isfinite(p[0]):
            return Reply(DENIED, "Interval: message id is not a number")
        change = self._ctx.schedule.set_interval_us(int(p[0]), p[1], now_s)
        return Reply(ACCEPTED) if change.accepted else Reply(DENIED, change.reason)

    def _request_capabilities(self, p: tuple[float, ...], now_s: float) -> Reply:
        """AUTOPILOT_VERSION once; ArduPilot wants param 1 = 1 (FAILED otherwise), PX4 does not."""
        if self._ctx.personality is Personality.ARDUCOPTER and p[0] != 1.0:
            return Reply(FAILED, "Capabilities: param1 must be 1")
        return Reply(ACCEPTED, send_once=(ids.AUTOPILOT_VERSION,))

    def _request_message(self, p: tuple[float, ...], now_s: float) -> Reply:
        msg_id = int(p[0]) if math.isfinite(p[0]) else -1
        if msg_id < 0 or not self._ctx.can_build(msg_id):
            return Reply(DENIED, f"Request: message {p[0]:g} not available")
        return Reply(ACCEPTED, send_once=(msg_id,))
