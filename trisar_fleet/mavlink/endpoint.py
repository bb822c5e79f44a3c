"""The vehicle's MAVLink 2 endpoint over UDP: makes a Vehicle look like ArduCopter or PX4 SITL.

A thin adapter owned by the drone's one loop thread: `drain()` reads every waiting datagram
without blocking and acts on it, `service(state)` sends what is due by sim time (heartbeat
included), runs PX4's offboard-loss rule and the mission protocol's retries (missions.py). It
sends to HOST:gcs_port (contract/ports.py) from an ephemeral port, where clients' replies come
back. Bad input is counted (LinkCounters) and dropped; it never raises out of drain() and never
changes the vehicle's state. An impaired radio (radio.py; loss, latency, jitter, a baud cap)
may sit between the socket and the handlers, on the drone's clock. With a signing key
(signing.py) only correctly signed, fresh frames are acted on, SETUP_SIGNING sets or clears the
key, and it is never written to the tlog.
"""

from __future__ import annotations

import logging
import math
import select
import socket
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import ClassVar, Protocol, cast

from pymavlink.dialects.v20 import ardupilotmega as mavlink2

from trisar_fleet.contract.closing import Closing
from trisar_fleet.contract.frames import GeodeticOrigin
from trisar_fleet.contract.link_impairment import PERFECT_LINK, LinkImpairment
from trisar_fleet.contract.personality import MODE_GUIDED, Personality, mode_table
from trisar_fleet.contract.ports import DEFAULT_MAVLINK_HOST, gcs_port, system_id
from trisar_fleet.contract.serial_port import SerialPort
from trisar_fleet.contract.signing import SETUP_SIGNING_ID
from trisar_fleet.mavlink import rc
from trisar_fleet.mavlink import schedule as ids
from trisar_fleet.mavlink.calibration import Calibrations
from trisar_fleet.mavlink.capabilities import banner
from trisar_fleet.mavlink.codec import (
    MAV_COMP_ID_AUTOPILOT1,
    MAX_DATAGRAM_BYTES,
    FrameParser,
    FrameWriter,
    LinkCounters,
    Message,
)
from trisar_fleet.mavlink.commands import (
    ACCEPTED,
    CMD_DO_SEND_BANNER,
    CMD_NAV_TAKEOFF,
    CMD_PREFLIGHT_REBOOT_SHUTDOWN,
    UNSUPPORTED,
    CommandContext,
    CommandedVehicle,
    Commander,
    Reply,
)
from trisar_fleet.mavlink.goto import GUIDED_ALTITUDE, GUIDED_GOTO
from trisar_fleet.mavlink.messages import Identity, MessageBuilder
from trisar_fleet.mavlink.missions import MissionServer, MissionVehicle
from trisar_fleet.mavlink.offboard import DEFAULT_LOSS_TIMEOUT_S, LossAction, OffboardWatch
from trisar_fleet.mavlink.params import (
    LocalParams,
    ParamBridge,
    ParamEntry,
    ParamRefused,
    ParamSource,
    ScaledAlias,
)
from trisar_fleet.mavlink.radio import SETPOINT_IDS, Radio, first_frame
from trisar_fleet.mavlink.reboot import RUNNING, Phase, RebootCycle, reboot_reply
from trisar_fleet.mavlink.schedule import ARDUCOPTER_RATES_HZ, TelemetrySchedule
from trisar_fleet.mavlink.setpoints import (
    DecodedSetpoint,
    SetpointMessage,
    VehicleFrame,
    decode_target,
)
from trisar_fleet.mavlink.signing import LinkSigning
from trisar_fleet.mavlink.tlog import TlogWriter
from trisar_fleet.vehicle.mission import MissionResult
from trisar_fleet.vehicle.types import (
    Accepted,
    CommandOutcome,
    NavStatus,
    PositionTarget,
    Refused,
    VehicleState,
    VelocitySetpoint,
)

logger = logging.getLogger(__name__)

STATUSTEXT_MAX_CHARS = 50
HEARTBEAT_WALL_PERIOD_S = 1.0
MAX_DATAGRAMS_PER_DRAIN = 256
RECV_BUFFER_BYTES = 1 << 21  # bursts (MAVProxy param fetches, fuzzing) wait here, not dropped
BATCH_MAX_BYTES = 1200  # a telemetry batch stays within one Ethernet frame on a real link
_GCS_TYPES = frozenset({mavlink2.MAV_TYPE_GCS})
_GLOBAL_TARGET = mavlink2.MAVLink_set_position_target_global_int_message
_AMSL_FRAMES = frozenset({mavlink2.MAV_FRAME_GLOBAL, mavlink2.MAV_FRAME_GLOBAL_INT})
_SEVERITY_BY_NAME = {
    "emergency": 0,
    "alert": 1,
    "critical": 2,
    "error": 3,
    "warning": 4,
    "notice": 5,
    "info": 6,
    "debug": 7,
}
# PX4's names for vehicle parameters of the same unit and meaning.
PX4_ALIASES: dict[str, str | ScaledAlias] = {
    "MIS_TAKEOFF_ALT": "TKOFF_ALT",
    "MPC_XY_VEL_MAX": "SPD_MAX_XY",
    "MPC_Z_VEL_MAX_UP": "SPD_MAX_UP",
    "MPC_Z_VEL_MAX_DN": "SPD_MAX_DN",
    "RTL_RETURN_ALT": "RTL_ALT",
    "COM_DL_LOSS_T": "FS_GCS_TIMEOUT",
    "MPC_XY_CRUISE": "WP_SPEED",
    "MPC_Z_V_AUTO_UP": "WP_SPEED_UP",
    "MPC_Z_V_AUTO_DN": "WP_SPEED_DN",
    "MPC_ACC_HOR": "WP_ACCEL",
    "NAV_ACC_RAD": "WP_RADIUS",
    "RC_MAP_ROLL": "RCMAP_ROLL",
    "RC_MAP_PITCH": "RCMAP_PITCH",
    "RC_MAP_THROTTLE": "RCMAP_THROTTLE",
    "RC_MAP_YAW": "RCMAP_YAW",
    "MPC_VEL_MANUAL": "MAN_SPD_XY",
    "MPC_MAN_TILT_MAX": "ANGLE_MAX",
    "MPC_MAN_Y_MAX": "YAW_RATE_MAX",
}
ARDUCOPTER_ALIASES: dict[str, str | ScaledAlias] = {  # ArduCopter's WPNAV_* are centimetres
    "WPNAV_SPEED": ScaledAlias("WP_SPEED", 100.0),
    "WPNAV_SPEED_UP": ScaledAlias("WP_SPEED_UP", 100.0),
    "WPNAV_SPEED_DN": ScaledAlias("WP_SPEED_DN", 100.0),
    "WPNAV_ACCEL": ScaledAlias("WP_ACCEL", 100.0),
    "WPNAV_RADIUS": ScaledAlias("WP_RADIUS", 100.0),
    "LOIT_SPEED": ScaledAlias("MAN_SPD_XY", 100.0),
}


class EndpointVehicle(CommandedVehicle, Protocol):
    """The Vehicle as the endpoint drives it (trisar_fleet/vehicle/vehicle.py: Vehicle)."""

    def set_velocity(self, sp: VelocitySetpoint) -> CommandOutcome: ...
    def gcs_heartbeat(self) -> None: ...


class NavigatingVehicle(EndpointVehicle, MissionVehicle, Protocol):
    """A vehicle that also flies positions and missions (the real one; test doubles may not)."""

    def set_target(self, target: PositionTarget) -> CommandOutcome: ...
    def nav_status(self) -> NavStatus: ...
    def mission_seq(self) -> int: ...
    def mission_reached(self) -> list[int]: ...
    def configure_missions(self, first_seq: int, end_in_hold: bool) -> None: ...


@dataclass(frozen=True, slots=True)
class EndpointConfig:
    """Who the vehicle is and where it talks: instance i has system id i + 1."""

    instance: int
    personality: Personality
    origin: GeodeticOrigin
    host: str = DEFAULT_MAVLINK_HOST
    port_base: int | None = None
    shared_gcs: tuple[str, int] | None = None
    tlog_path: Path | None = None
    signing_key: bytes | None = None  # the 32-byte secret; None: no signing
    serial: tuple[str, int] | None = None  # (device, baud): MAVLink over this serial line
    uplink: LinkImpairment = PERFECT_LINK  # ground to vehicle
    downlink: LinkImpairment = PERFECT_LINK  # vehicle to ground
    impairment_seed: int = 0

    @property
    def system_id(self) -> int:
        """Return the MAVLink system id."""
        return system_id(self.instance)

    @property
    def gcs_address(self) -> tuple[str, int]:
        """Return where the MAVLink stream goes."""
        return self.host, gcs_port(self.personality, self.instance, self.port_base)


def px4_offboard_params() -> LocalParams:
    """Return PX4's offboard-loss parameters, which the endpoint itself enforces."""
    return LocalParams(
        {
            "COM_OF_LOSS_T": (DEFAULT_LOSS_TIMEOUT_S, 0.1, 60.0, False),
            "COM_OBL_RC_ACT": (float(LossAction.POSITION), 0.0, 5.0, True),
        }
    )


class MavlinkEndpoint(Closing):
    """One vehicle's MAVLink link; a context manager, close() releases the socket and tlog."""

    def __init__(
        self,
        vehicle: EndpointVehicle,
        config: EndpointConfig,
        params: Sequence[ParamSource] = (),
        takeoff_alt_param: str = "TKOFF_ALT",
        *,
        clock: Callable[[], float] = time.monotonic,
        pause_clock: Callable[[], float] | None = None,
    ) -> None:
        self.config = config
        impaired = config.uplink.active or config.downlink.active
        seed = config.impairment_seed
        self.radio = (
            Radio(config.uplink, config.downlink, seed, clock, pause_clock) if impaired else None
        )
        self.counters = LinkCounters()
        self._vehicle = vehicle
        self._sysid = config.system_id
        self._targets = [config.gcs_address]
        if config.shared_gcs is not None and config.shared_gcs != config.gcs_address:
            self._targets.append(config.shared_gcs)  # a fleet's one GCS port (MAVProxy --out)
        self._sock = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
        self._sock.setsockopt(socket.SOL_SOCKET, socket.SO_RCVBUF, RECV_BUFFER_BYTES)
        self._sock.bind((config.host, 0))
        self._sock.setblocking(False)
        self._readable = select.poll()  # asks whether a datagram waits without an exception
        self._readable.register(self._sock, select.POLLIN)
        self._serial = SerialPort(*config.serial) if config.serial else None
        self._tlog = TlogWriter(config.tlog_path) if config.tlog_path else None
        self.signing = LinkSigning(config.signing_key)
        self._parser = FrameParser(self.counters, self.signing, stream=self._serial is not None)
        self._writer = FrameWriter(self._sysid, self._emit, self.counters, self.signing)
        self._mav = self._writer.mav
        modes = mode_table(config.personality)
        self._builder = MessageBuilder(
            Identity(self._sysid, config.personality, modes, config.origin)
        )
        self._px4 = config.personality is Personality.PX4
        self.schedule = TelemetrySchedule(None if self._px4 else ARDUCOPTER_RATES_HZ)
        self.offboard = OffboardWatch()
        self._local = px4_offboard_params() if self._px4 else LocalParams({})
        self.params = ParamBridge(
            [*params, self._local],
            config.personality,
            PX4_ALIASES if self._px4 else ARDUCOPTER_ALIASES,
        )
        self._takeoff_param = takeoff_alt_param
        self.reboot = RebootCycle()
        self.on_param_set: Callable[[], None] | None = None  # e.g. save the parameter file
        self.calibrations = Calibrations(
            config.personality,
            self._mav,
            send=self._writer.send,
            statustext=self.statustext,
            state=vehicle.state,
            reboot=self.reboot.request,
        )
        self._commander = Commander(
            vehicle,
            CommandContext(
                personality=config.personality,
                modes=modes,
                origin=config.origin,
                schedule=self.schedule,
                offboard=self.offboard,
                can_build=self._builder.can_build,
                default_takeoff_alt_m=self._default_takeoff_alt_m,
                on_guided=self._on_guided,
                extra_handlers={
                    CMD_PREFLIGHT_REBOOT_SHUTDOWN: self._reboot_command,
                    CMD_DO_SEND_BANNER: self._banner_command,
                    **self.calibrations.handlers,
                },
            ),
        )
        self._state = vehicle.state()
        navigates = hasattr(vehicle, "nav_status")  # test doubles may fly velocity only
        self._nav = cast(NavigatingVehicle, vehicle) if navigates else None
        if self._nav is not None:
            # ArduCopter keeps home at mission seq 0 and ends a mission loitering in AUTO;
            # PX4 numbers from 0 and ends it in AUTO.LOITER.
            self._nav.configure_missions(0 if self._px4 else 1, end_in_hold=self._px4)
        self._rc = cast(rc.RcVehicle, vehicle) if hasattr(vehicle, "rc_override") else None
        if hasattr(vehicle, "configure_rc"):
            vehicle.configure_rc(config.personality)  # its RC rules and boot mode
            self._state = vehicle.state()
        self.missions = MissionServer(
            cast(MissionVehicle, vehicle),
            self._mav,
            self._writer.send,
            origin=config.origin,
            home_at_zero=not self._px4,
            counters=self.counters,
            statustext=lambda text: self.statustext("warning", text),
        )
        self._mission_seq = -1
        self._latest: DecodedSetpoint | None = None
        self._last_heartbeat_wall_s = -math.inf
        self._beat_status = (self._state.mode, self._state.armed)
        self.last_setpoint_seq: int | None = None
        self.setpoints_received = 0
        self._batch: list[bytes] | None = None  # frames held while service() runs
        self._batch_bytes = 0

    # ---- socket edge -------------------------------------------------------------------------

    @property
    def local_port(self) -> int:
        """Return the UDP port the vehicle sends from and listens on."""
        return int(self._sock.getsockname()[1])

    def fileno(self) -> int:
        """Return the socket's descriptor, for select()."""
        return (self._serial or self._sock).fileno()

    def _emit(self, frame: bytes) -> None:
        if self.reboot.silent:
            return  # a booting autopilot sends nothing
        if self._tlog is not None:
            self._tlog.write(frame)
        batch = self._batch
        if batch is None:
            self._send_datagram(frame)
            return
        if batch and self._batch_bytes + len(frame) > BATCH_MAX_BYTES:
            self._flush_batch()
        batch.append(frame)
        self._batch_bytes += len(frame)

    def _flush_batch(self) -> None:
        if self._batch:
            self._send_datagram(b"".join(self._batch))
            self._batch.clear()
            self._batch_bytes = 0

    def _send_datagram(self, data: bytes) -> None:
        if self.radio is not None:
            self.radio.send(data)
            return
        self._sendto(data)

    def _sendto(self, data: bytes) -> None:
        if self._serial is not None:
            self._serial.write(data)
            return
        for target in self._targets:
            try:
                self._sock.sendto(data, target)
            except OSError as exc:  # nobody listening yet (ICMP refused) or buffer full
                logger.debug("sysid %d: send to %s failed: %s", self._sysid, target, exc)

    def drain(self, max_datagrams: int = MAX_DATAGRAMS_PER_DRAIN) -> int:
        """Read and handle the datagrams waiting (at most max_datagrams); return how many.

        The bound keeps a flood from starving the loop: physics and heartbeats go on between
        drains, and the rest waits in the socket buffer.
        """
        count = 0
        while count < max_datagrams:
            try:
                data = self._read()
            except (BlockingIOError, InterruptedError):
                break
            except OSError as exc:  # e.g. ECONNREFUSED reported for an earlier send
                logger.debug("sysid %d: recv error: %s", self._sysid, exc)
                continue
            if data is None:
                break
            count += 1
            if self.radio is None:
                self._take(data)
            else:
                self._arrived(data)
                self.radio.receive(data)
        self._pump_radio()
        return count

    def _read(self) -> bytes | None:
        """Return one datagram (or the serial bytes waiting); None or BlockingIOError: none.

        A zero-timeout poll first: cheaper than the BlockingIOError an empty socket raises,
        which every drain of a readable socket would otherwise end with.
        """
        if self._serial is not None:
            return self._serial.read()
        if not self._readable.poll(0):
            return None
        return self._sock.recv(MAX_DATAGRAM_BYTES)

    def _take(self, data: bytes) -> None:
        if self.reboot.silent:
            return  # nor hears anything
        self._builder.fix_nav()  # the last pass's, before a handler changes what it describes
        for msg in self._parser.parse(data):
            self._handle(msg)

    def _arrived(self, data: bytes) -> None:
        """Note a setpoint at the antenna: lockstep waits for it to arrive, not to get through.

        A tick names the setpoint the ground sent for its step; once the radio has it (or lost
        it) the vehicle steps, flying it when the radio delivers it, as a real one would.
        """
        frame = first_frame(data)
        if frame is not None and frame[0] in SETPOINT_IDS:
            self.last_setpoint_seq = frame[1]
            self.setpoints_received += 1

    def _pump_radio(self) -> None:
        """Hand on what the radio delivers by now, both ways."""
        if self.radio is None:
            return
        for data in self.radio.received():
            self._take(data)
        for data in self.radio.sendable():
            self._sendto(data)

    # ---- periodic ----------------------------------------------------------------------------

    def service(self, state: VehicleState, wall_s: float) -> None:
        """Run personality rules, emit vehicle events, send the telemetry due at state's time.

        What one call sends leaves in as few datagrams as fit (several frames per datagram, as
        ArduPilot sends them): one sendto per pass instead of one per message.
        """
        self._batch = []
        try:
            self._service(state, wall_s)
        finally:
            self._flush_batch()
            self._batch = None
        self._pump_radio()

    def _service(self, state: VehicleState, wall_s: float) -> None:
        phase = self.reboot.step(state.sim_time_s, wall_s)
        if phase is not RUNNING:  # a running autopilot is never silent
            if phase is Phase.POWER_OFF:
                self._power_off(state)
            if self.reboot.silent:
                return
            if phase is Phase.BOOTED:
                state = self._booted(state)
        self._state = state
        self.calibrations.service(state.sim_time_s)
        self.signing.catch_up()
        if self._px4:
            self._offboard_loss(state)
        self.missions.service()
        if self._nav is not None:
            self._mission_progress(self._nav, state)
        due = self.schedule.due(state.sim_time_s)
        if self._rc is not None and (ids.RC_CHANNELS in due or ids.SERVO_OUTPUT_RAW in due):
            self._builder.rc = rc.snapshot(self._rc)
        wall_due = wall_s - self._last_heartbeat_wall_s >= HEARTBEAT_WALL_PERIOD_S
        changed = (state.mode, state.armed) != self._beat_status  # mode changes show at once
        beat = wall_due or changed or ids.HEARTBEAT in due
        if not (beat or due):
            return  # most passes send nothing
        shown = self.reboot.since_boot(state)  # time_boot_ms counts from the last power cycle
        if beat:
            self._beat_status = (state.mode, state.armed)
            self._last_heartbeat_wall_s = wall_s
            self._writer.send_fields(ids.HEARTBEAT, self._builder.heartbeat(shown))
        for msg_id in due:
            if msg_id != ids.HEARTBEAT:
                self._writer.send_fields(msg_id, self._builder.fields(msg_id, shown))

    def _mission_progress(self, vehicle: NavigatingVehicle, state: VehicleState) -> None:
        """Hand the nav status to the builder; report reached items and a new current item."""
        self._builder.nav_from(vehicle.nav_status)  # built only if a message of this pass shows it
        for seq in vehicle.mission_reached():
            self._writer.send(self._mav.mission_item_reached_encode(seq))
        mission_seq = vehicle.mission_seq()
        if mission_seq != self._mission_seq:
            self._mission_seq = mission_seq
            shown = self.reboot.since_boot(state)
            self._writer.send_fields(ids.MISSION_CURRENT, self._builder.mission_current(shown))

    def statustext(self, severity: int | str, text: str) -> None:
        """Send a STATUSTEXT, chunked into 50-character pieces as MAVLink 2 allows."""
        level = severity if isinstance(severity, int) else _SEVERITY_BY_NAME.get(severity, 6)
        raw = text.encode("utf-8", "replace")
        chunks = [raw[i : i + STATUSTEXT_MAX_CHARS] for i in range(0, len(raw), 50)] or [b""]
        text_id = (self.counters.sent % 65535) + 1 if len(chunks) > 1 else 0
        for seq, chunk in enumerate(chunks):
            self._writer.send(self._mav.statustext_encode(level, chunk, text_id, seq))

    def restart_streams(self, sim_time_s: float) -> None:
        """Forget time-based state after a sim reset moved the clock back."""
        self.schedule.restart(sim_time_s)
        self._builder.restart()
        self.reboot.reset()
        self.calibrations.reset()
        self.offboard.reset()
        self._latest = None
        if self.radio is not None:
            self.radio.restart()

    def _offboard_loss(self, state: VehicleState) -> None:
        if state.mode is not MODE_GUIDED:
            return
        if not self.offboard.lost(state.sim_time_s, self._local.get("COM_OF_LOSS_T")):
            return
        action = LossAction(int(self._local.get("COM_OBL_RC_ACT")))
        self._vehicle.set_mode(action.mode)
        self.statustext("warning", f"Failsafe: offboard lost, switching to {action.mode.name}")
        logger.warning("sysid %d: offboard setpoints lost, %s", self._sysid, action.mode.name)

    def _default_takeoff_alt_m(self) -> float:
        return self.params.entry(self._takeoff_param).wire_value

    def _on_guided(self) -> None:
        if self._latest is not None and self._px4:
            self._fly_setpoint(self._latest)

    def _fly_setpoint(self, decoded: DecodedSetpoint) -> CommandOutcome:
        sp = decoded.setpoint
        if isinstance(sp, PositionTarget):
            if self._nav is None:
                return Refused("Setpoint: this vehicle flies velocity only")
            return self._nav.set_target(sp)
        return self._vehicle.set_velocity(sp)

    # ---- reboot and identity ------------------------------------------------------------------

    def _reboot_command(self, p: tuple[float, ...], now_s: float) -> Reply:
        reply = reboot_reply(self.config.personality, p, self._vehicle.state().armed)
        if reply.result == ACCEPTED and int(p[0]) != 0:
            self.reboot.request()
        return reply

    def _banner_command(self, p: tuple[float, ...], now_s: float) -> Reply:
        if self._px4:
            return Reply(UNSUPPORTED)
        self._send_banner()
        return Reply(ACCEPTED)

    def _send_banner(self) -> None:
        for line in banner(self.config.personality, self._sysid):
            self.statustext("info", line)

    def _power_off(self, state: VehicleState) -> None:
        """The reboot starts: motors stop (a forced reboot in the air cuts them), link silent."""
        if state.armed:
            self._vehicle.disarm(force=True)
        logger.info("sysid %d: rebooting (%.1f s silent)", self._sysid, self.reboot.silent_s)

    def _booted(self, state: VehicleState) -> VehicleState:
        """The autopilot is up again: fresh autopilot state, streams and banner."""
        reboot = getattr(self._vehicle, "reboot", None)
        if reboot is not None:
            reboot()
            state = self._vehicle.state()
        self.schedule.restart(state.sim_time_s)
        self._builder.restart()
        self.calibrations.reset()
        self.offboard.reset()
        self._latest = None
        self._last_heartbeat_wall_s = -math.inf
        self._send_banner()
        logger.info("sysid %d: rebooted", self._sysid)
        return state

    # ---- incoming ----------------------------------------------------------------------------

    def _for_me(self, msg: Message) -> bool:
        if msg.get_srcSystem() == self._sysid:
            return False
        target = getattr(msg, "target_system", 0)
        comp = getattr(msg, "target_component", 0)
        return target in (0, self._sysid) and comp in (0, MAV_COMP_ID_AUTOPILOT1)

    def _handle(self, msg: Message) -> None:
        if self._tlog is not None and msg.get_msgId() != SETUP_SIGNING_ID:  # the key stays off disk
            self._tlog.write(bytes(msg.get_msgbuf()))
        if not self._for_me(msg):
            self.counters.other_target += 1
            return
        handler = self._HANDLERS.get(msg.get_type())
        if handler is not None:
            handler(self, msg)

    def _on_heartbeat(self, msg: Message) -> None:
        if msg.type in _GCS_TYPES:
            self._vehicle.gcs_heartbeat()

    def _ack(self, msg: Message, command: int, reply: Reply) -> None:
        self._writer.send(
            self._mav.command_ack_encode(
                command, reply.result, 0, 0, msg.get_srcSystem(), msg.get_srcComponent()
            )
        )
        if reply.reason:
            self.statustext("warning", reply.reason)
            logger.warning("sysid %d: command %d refused: %s", self._sysid, command, reply.reason)
        if reply.result == ACCEPTED:
            shown = self.reboot.since_boot(self._vehicle.state())
            for msg_id in reply.send_once:
                self._writer.send_fields(msg_id, self._builder.fields(msg_id, shown))

    def _on_command_long(self, msg: Message) -> None:
        params = (
            msg.param1,
            msg.param2,
            msg.param3,
            msg.param4,
            msg.param5,
            msg.param6,
            msg.param7,
        )
        reply = self._commander.command(msg.command, params, self._vehicle.state().sim_time_s)
        self._ack(msg, msg.command, reply)

    def _on_command_int(self, msg: Message) -> None:
        z = msg.z
        if msg.command == CMD_NAV_TAKEOFF:
            z = self._takeoff_z_as_long(msg.frame, z)
        params = (msg.param1, msg.param2, msg.param3, msg.param4, float(msg.x), float(msg.y), z)
        now = self._vehicle.state().sim_time_s
        reply = self._commander.command(msg.command, params, now, frame=msg.frame)
        self._ack(msg, msg.command, reply)

    def _takeoff_z_as_long(self, frame: int, z: float) -> float:
        """Return COMMAND_INT NAV_TAKEOFF's z as COMMAND_LONG param 7 means it here.

        Relative frames give metres above home, global (AMSL) frames metres above sea level;
        COMMAND_LONG's p7 is above home for ArduCopter and AMSL for PX4.
        """
        if not math.isfinite(z):
            return z
        home_amsl = self.config.origin.alt_m + self._vehicle.state().home_enu_m[2]
        above_home = z - home_amsl if frame in _AMSL_FRAMES else z
        return above_home + home_amsl if self._px4 else above_home

    def _on_set_mode(self, msg: Message) -> None:
        reply = self._commander.set_mode(
            msg.base_mode, msg.custom_mode, self._vehicle.state().sim_time_s
        )
        if reply.reason:
            self.statustext("warning", reply.reason)

    def _on_setpoint(self, msg: Message) -> None:
        if self.radio is None:  # else counted at the antenna (_arrived)
            self.last_setpoint_seq = msg.get_seq()
            self.setpoints_received += 1
        is_global = type(msg) is _GLOBAL_TARGET
        state = self._state
        fields = (  # in field order: NamedTuples built with tuple.__new__, as VehicleState
            msg.coordinate_frame,
            msg.type_mask,
            (msg.lat_int, msg.lon_int, msg.alt) if is_global else (msg.x, msg.y, msg.z),
            (msg.vx, msg.vy, msg.vz),
            (msg.afx, msg.afy, msg.afz),
            msg.yaw,
            msg.yaw_rate,
            is_global,
        )
        here = (state.pos_enu_m, state.attitude_rpy_rad[2], state.home_enu_m, self.config.origin)
        decoded = decode_target(
            tuple.__new__(SetpointMessage, fields), tuple.__new__(VehicleFrame, here)
        )
        if not isinstance(decoded, DecodedSetpoint):
            if decoded.invalid:
                self.counters.invalid_values += 1
            else:
                self.counters.unsupported += 1
            logger.debug("sysid %d: setpoint not flown: %s", self._sysid, decoded.reason)
            return
        self._latest = decoded
        self.offboard.setpoint(state.sim_time_s)
        if state.mode is MODE_GUIDED:
            outcome = self._fly_setpoint(decoded)
            if isinstance(outcome, Accepted):
                self._builder.target_ned = (decoded.vel_ned_m_s, decoded.yaw_ned_rad)

    def _on_rc_override(self, msg: Message) -> None:
        if self._rc is not None:
            self._rc.rc_override(rc.override_values(msg))

    def _on_manual_control(self, msg: Message) -> None:
        if msg.target not in (0, self._sysid):  # MANUAL_CONTROL names its target `target`
            self.counters.other_target += 1
            return
        if self._rc is not None:
            self._rc.manual_control(msg.x, msg.y, msg.z, msg.r)

    def _on_request_data_stream(self, msg: Message) -> None:
        now = self._state.sim_time_s
        self.schedule.set_stream(msg.req_stream_id, msg.req_message_rate, bool(msg.start_stop), now)

    def _on_mission_item(self, msg: Message) -> None:
        """An upload's item, or a guided goto (current = 2, or 3: altitude only)."""
        scaled = msg.get_type() == "MISSION_ITEM_INT"
        if msg.current in (GUIDED_GOTO, GUIDED_ALTITUDE) and msg.mission_type == 0:
            self._guided_goto(msg, scaled)
            return
        self.missions.on_item(msg)

    def _guided_goto(self, msg: Message, scaled: bool) -> None:
        """ArduPilot's guided goto (goto.GotoCommands.guided_goto); one MISSION_ACK."""
        outcome = self._commander.goto.guided_goto(
            msg.current, msg.frame, (msg.x, msg.y, msg.z), scaled
        )
        result = MissionResult.ACCEPTED if isinstance(outcome, Accepted) else MissionResult.ERROR
        self._writer.send(
            self._mav.mission_ack_encode(
                msg.get_srcSystem(), msg.get_srcComponent(), int(result), msg.mission_type
            )
        )
        if isinstance(outcome, Refused):
            self.missions.tell(outcome.reason, (msg.get_srcSystem(), msg.get_srcComponent()))

    def _on_mission_set_current(self, msg: Message) -> None:
        if self.missions.on_set_current(msg) and self._nav is not None:
            self._mission_seq = -1  # MISSION_CURRENT goes out with the next pass

    def _send_param(self, entry: ParamEntry) -> None:
        self._writer.send(
            self._mav.param_value_encode(
                entry.name.encode(), entry.wire_value, entry.param_type, entry.count, entry.index
            )
        )

    def _on_param_request_list(self, msg: Message) -> None:
        self._send_banner()  # as ArduPilot: a parameter fetch is how a GCS hears who we are
        for name in self.params.names():
            self._send_param(self.params.entry(name))

    def _on_param_request_read(self, msg: Message) -> None:
        name = _param_name(msg.param_id)
        try:
            entry = (
                self.params.entry_at(msg.param_index)
                if msg.param_index >= 0
                else (self.params.entry(name))
            )
        except KeyError:
            self.counters.invalid_values += 1
            logger.debug("sysid %d: no parameter %r / %d", self._sysid, name, msg.param_index)
            return
        self._send_param(entry)

    def _on_param_set(self, msg: Message) -> None:
        name = _param_name(msg.param_id)
        try:
            entry = self.params.set(name, msg.param_value, msg.param_type)
        except KeyError:
            self.counters.invalid_values += 1
            self.statustext("warning", f"Param: no parameter {name}")
            return
        except ParamRefused as exc:
            self.counters.invalid_values += 1
            self.statustext("warning", f"Param: {exc}")
            entry = self.params.entry(name)
        else:
            logger.info("sysid %d: param %s = %g", self._sysid, name, msg.param_value)
            if self.on_param_set is not None:
                self.on_param_set()
        self._send_param(entry)

    def _on_setup_signing(self, msg: Message) -> None:
        """ArduPilot's SETUP_SIGNING: the new key (all zeros and timestamp 0: none) takes over.

        On a signed link only a frame signed with the current key gets here, so only who holds
        the key may change it; an unsigned link accepts it from anyone, as ArduPilot does.
        """
        self.signing.set_key(bytes(msg.secret_key), msg.initial_timestamp)
        state = "on" if self.signing.enabled else "off"
        logger.info(
            "sysid %d: signing %s (SETUP_SIGNING from %d)", self._sysid, state, msg.get_srcSystem()
        )

    _HANDLERS: ClassVar[dict[str, Callable[[MavlinkEndpoint, Message], None]]] = {
        "HEARTBEAT": _on_heartbeat,
        "COMMAND_LONG": _on_command_long,
        "COMMAND_INT": _on_command_int,
        "SET_MODE": _on_set_mode,
        "SET_POSITION_TARGET_LOCAL_NED": _on_setpoint,
        "SET_POSITION_TARGET_GLOBAL_INT": _on_setpoint,
        "REQUEST_DATA_STREAM": _on_request_data_stream,
        "RC_CHANNELS_OVERRIDE": _on_rc_override,
        "MANUAL_CONTROL": _on_manual_control,
        "MISSION_COUNT": lambda self, m: self.missions.on_count(m),
        "MISSION_ITEM": _on_mission_item,
        "MISSION_ITEM_INT": _on_mission_item,
        "MISSION_REQUEST_LIST": lambda self, m: self.missions.on_request_list(m),
        "MISSION_REQUEST": lambda self, m: self.missions.on_request(m, legacy=True),
        "MISSION_REQUEST_INT": lambda self, m: self.missions.on_request(m, legacy=False),
        "MISSION_CLEAR_ALL": lambda self, m: self.missions.on_clear_all(m),
        "MISSION_SET_CURRENT": _on_mission_set_current,
        "MISSION_ACK": lambda self, m: self.missions.on_ack(m),
        "PARAM_REQUEST_LIST": _on_param_request_list,
        "PARAM_REQUEST_READ": _on_param_request_read,
        "PARAM_SET": _on_param_set,
        "SETUP_SIGNING": _on_setup_signing,
        "COMMAND_ACK": lambda self, m: self.calibrations.on_command_ack(self._state.sim_time_s),
    }

    # ---- lifetime ----------------------------------------------------------------------------

    def close(self) -> None:
        """Close the socket and the tlog; safe to call twice."""
        self._sock.close()
        if self._serial is not None:
            self._serial.close()
        if self._tlog is not None:
            self._tlog.close()


def _param_name(raw: bytes | str) -> str:
    """Return a PARAM_* param_id as text (pymavlink hands bytes or str, NUL-trimmed)."""
    text = raw.decode("ascii", "replace") if isinstance(raw, bytes) else str(raw)
    return text.split("\x00", 1)[0]
