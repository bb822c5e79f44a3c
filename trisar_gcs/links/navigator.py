"""Goto and missions over one MavlinkLink, the way each autopilot expects to be told.

ArduCopter: GUIDED, then a guided goto (MISSION_ITEM_INT with current = 2, frame
GLOBAL_RELATIVE_ALT_INT, answered by MISSION_ACK, as MAVProxy's `guided` and DroneKit's
`simple_goto` send it) or a one-shot SET_POSITION_TARGET_GLOBAL_INT; a mission flies in AUTO
(custom mode 3) after MAV_CMD_MISSION_START. PX4: MAV_CMD_DO_REPOSITION as COMMAND_INT with the
change-mode flag and an AMSL altitude (MAVSDK's `goto_location`); a mission flies in AUTO.MISSION.
Both: MAV_CMD_DO_CHANGE_SPEED, and progress from MISSION_CURRENT and MISSION_ITEM_REACHED.

Telemetry is decoded only while a Navigator is open (it subscribes on the link), so a link that
streams the study's velocity setpoints costs what it did. Mission seqs here are the vehicle's
(ArduCopter: home is 0, the plan's first item 1; PX4: the plan's first item is 0). See
docs/missions.md#scripting-goto-and-missions-in-python.
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

from pymavlink.dialects.v20 import common as mavlink2

from trisar_fleet.contract.closing import Closing
from trisar_fleet.contract.frames import GeodeticOrigin, geodetic_to_enu
from trisar_fleet.contract.personality import (
    PX4_MAIN_AUTO,
    FlightMode,
    Personality,
    px4_custom_mode,
)
from trisar_gcs.errors import MissionRejected, MissionTimeout, NavigationTimeout
from trisar_gcs.links.mavlink_link import (
    AUTOPILOT_COMPONENT_ID,
    PX4_TAKEOFF_ALT_PARAM,
    CommandSpec,
    MavlinkLink,
    arm_command,
    custom_mode_command,
    mode_command,
    takeoff_command,
)
from trisar_gcs.links.mission_transfer import MissionTransfer, result_name
from trisar_gcs.plans.items import HomePosition, MissionType, Plan
from trisar_gcs.plans.wire import from_wire, to_wire

ARDUCOPTER_AUTO = 3
PX4_AUTO_MISSION = px4_custom_mode(PX4_MAIN_AUTO, 4)
GUIDED_GOTO_CURRENT = 2  # MISSION_ITEM.current = 2: ArduPilot's "guided mode" waypoint
POSITION_ONLY_TYPE_MASK = 3576  # SET_POSITION_TARGET_*: position only (ArduPilot's 0x0DF8)
SPEED_TYPE_GROUND = 1.0
DEFAULT_ARRIVAL_RADIUS_M = 1.0

_TELEMETRY_IDS = frozenset(
    {
        mavlink2.MAVLINK_MSG_ID_GLOBAL_POSITION_INT,
        mavlink2.MAVLINK_MSG_ID_HOME_POSITION,
        mavlink2.MAVLINK_MSG_ID_MISSION_CURRENT,
        mavlink2.MAVLINK_MSG_ID_MISSION_ITEM_REACHED,
        mavlink2.MAVLINK_MSG_ID_MISSION_ACK,
    }
)


@dataclass(frozen=True, slots=True)
class GlobalPosition:
    """The vehicle's last GLOBAL_POSITION_INT in degrees, metres and m/s (NED velocity)."""

    lat_deg: float
    lon_deg: float
    alt_m: float  # above mean sea level
    relative_alt_m: float  # above home
    vel_ned_m_s: tuple[float, float, float]
    time_boot_ms: int


def speed_command(speed_m_s: float) -> CommandSpec:
    """MAV_CMD_DO_CHANGE_SPEED: p1 = 1 ground speed, p2 m/s, p3 = -1 throttle unchanged."""
    params = (SPEED_TYPE_GROUND, speed_m_s, -1.0, 0.0, 0.0, 0.0, 0.0)
    return CommandSpec("DO_CHANGE_SPEED", mavlink2.MAV_CMD_DO_CHANGE_SPEED, params)


def reposition_command(
    lat_deg: float,
    lon_deg: float,
    alt_amsl_m: float,
    speed_m_s: float = -1.0,
    yaw_rad: float = math.nan,
) -> CommandSpec:
    """MAV_CMD_DO_REPOSITION as COMMAND_INT, GLOBAL_INT frame, change-mode flag (as MAVSDK)."""
    flags = float(mavlink2.MAV_DO_REPOSITION_FLAGS_CHANGE_MODE)
    params = (speed_m_s, flags, 0.0, yaw_rad, lat_deg, lon_deg, alt_amsl_m)
    return CommandSpec(
        "DO_REPOSITION", mavlink2.MAV_CMD_DO_REPOSITION, params, mavlink2.MAV_FRAME_GLOBAL_INT
    )


def mission_start_command() -> CommandSpec:
    """MAV_CMD_MISSION_START from the current item to the last (p1 = p2 = 0)."""
    return CommandSpec("MISSION_START", mavlink2.MAV_CMD_MISSION_START, (0.0,) * 7)  # type: ignore[arg-type]


def distance_m(lat_deg: float, lon_deg: float, alt_m: float, pos: GlobalPosition) -> float:
    """Return the 3-D distance between a point (alt above home) and a position, in metres."""
    origin = GeodeticOrigin(lat_deg, lon_deg, 0.0)
    east, north, _ = geodetic_to_enu(pos.lat_deg, pos.lon_deg, 0.0, origin)
    return math.sqrt(east * east + north * north + (pos.relative_alt_m - alt_m) ** 2)


class Navigator(Closing):
    """Goto and mission calls on one link; blocking, each wait bounded. Context manager."""

    def __init__(self, link: MavlinkLink, transfer: MissionTransfer | None = None) -> None:
        self.link = link
        self.transfer = transfer or MissionTransfer(link)
        self.position: GlobalPosition | None = None
        self.home: HomePosition | None = None
        self.current_seq: int | None = None
        self.mission_state: int | None = None
        self.reached: list[int] = []
        self._mission_acks: list[int] = []
        self._unsubscribe: Callable[[], None] | None = link.subscribe(_TELEMETRY_IDS, self._take)

    def _take(self, msg: Any) -> None:
        name = msg.get_type()
        if name == "GLOBAL_POSITION_INT":
            self.position = GlobalPosition(
                msg.lat / 1e7,
                msg.lon / 1e7,
                msg.alt / 1000.0,
                msg.relative_alt / 1000.0,
                (msg.vx / 100.0, msg.vy / 100.0, msg.vz / 100.0),
                msg.time_boot_ms,
            )
        elif name == "HOME_POSITION":
            self.home = HomePosition(msg.latitude / 1e7, msg.longitude / 1e7, msg.altitude / 1000.0)
        elif name == "MISSION_CURRENT":
            self.current_seq = msg.seq
            self.mission_state = getattr(msg, "mission_state", 0)
        elif name == "MISSION_ITEM_REACHED":
            self.reached.append(msg.seq)
        elif name == "MISSION_ACK" and getattr(msg, "mission_type", 0) == 0:
            self._mission_acks.append(msg.type)

    @property
    def personality(self) -> Personality:
        """The vehicle's flight stack, from its heartbeat."""
        return self.link.personality

    def pump(self, timeout_s: float = 0.05) -> None:
        """Read telemetry for up to timeout_s and heartbeat when due."""
        self.link.keep_alive()
        self.link.poll(timeout_s)

    def wait_for(self, what: str, check: Callable[[], bool], timeout_s: float) -> None:
        """Pump until check() holds; raise NavigationTimeout naming what after timeout_s."""
        deadline = time.monotonic() + timeout_s
        while not check():
            left = deadline - time.monotonic()
            if left <= 0.0:
                raise NavigationTimeout(
                    f"vehicle {self.link.system_id}: {what} not in {timeout_s} s"
                )
            self.pump(min(left, 0.05))

    def request_home(self, timeout_s: float = 5.0) -> HomePosition:
        """Ask for HOME_POSITION (MAV_CMD_REQUEST_MESSAGE) unless one came; return it."""
        if self.home is None:
            msg_id = float(mavlink2.MAVLINK_MSG_ID_HOME_POSITION)
            spec = CommandSpec(
                "REQUEST_MESSAGE HOME_POSITION",
                mavlink2.MAV_CMD_REQUEST_MESSAGE,
                (msg_id, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0),
            )
            self.link.command(spec, timeout_s)
            self.wait_for("HOME_POSITION", lambda: self.home is not None, timeout_s)
        assert self.home is not None
        return self.home

    # -- take-off and goto ------------------------------------------------------------------

    def arm_and_takeoff(self, alt_m: float, timeout_s: float = 60.0) -> None:
        """Wait for pre-arm, arm and climb to alt_m above home, each stack's way.

        ArduCopter: GUIDED, arm, NAV_TAKEOFF p7 = alt_m. PX4: MIS_TAKEOFF_ALT = alt_m, arm,
        NAV_TAKEOFF (it then holds in AUTO.LOITER). Returns once within 0.5 m of alt_m.
        """
        link = self.link
        self.wait_for("pre-arm checks", lambda: link.prearm_ok, timeout_s)
        if self.personality is Personality.PX4:
            link.set_param(PX4_TAKEOFF_ALT_PARAM, alt_m)
        else:
            link.command(mode_command(Personality.ARDUCOPTER, FlightMode.GUIDED))
        link.command(arm_command())
        link.command(takeoff_command(self.personality, alt_m))
        self.wait_for(
            f"take-off to {alt_m} m",
            lambda: self.position is not None and self.position.relative_alt_m >= alt_m - 0.5,
            timeout_s,
        )

    def set_speed(self, speed_m_s: float, timeout_s: float = 5.0) -> None:
        """Set the ground speed of goto and mission legs (MAV_CMD_DO_CHANGE_SPEED)."""
        self.link.command(speed_command(speed_m_s), timeout_s)

    def goto(
        self,
        lat_deg: float,
        lon_deg: float,
        relative_alt_m: float,
        *,
        speed_m_s: float | None = None,
        timeout_s: float = 5.0,
    ) -> None:
        """Fly to a point (altitude above home) and hold there; return once the vehicle took it."""
        if self.personality is Personality.PX4:
            home = self.request_home(timeout_s)
            speed = -1.0 if speed_m_s is None else speed_m_s
            spec = reposition_command(lat_deg, lon_deg, home.alt_m + relative_alt_m, speed)
            self.link.command(spec, timeout_s)
            return
        self.link.command(mode_command(Personality.ARDUCOPTER, FlightMode.GUIDED), timeout_s)
        if speed_m_s is not None:
            self.set_speed(speed_m_s, timeout_s)
        self._guided_goto(lat_deg, lon_deg, relative_alt_m, timeout_s)

    def _guided_goto(self, lat_deg: float, lon_deg: float, alt_m: float, timeout_s: float) -> None:
        deadline = time.monotonic() + timeout_s
        while time.monotonic() < deadline:
            self._mission_acks.clear()
            self.link.mav.mission_item_int_send(
                self.link._target(),
                AUTOPILOT_COMPONENT_ID,
                0,
                mavlink2.MAV_FRAME_GLOBAL_RELATIVE_ALT_INT,
                mavlink2.MAV_CMD_NAV_WAYPOINT,
                GUIDED_GOTO_CURRENT,
                0,
                0.0,
                0.0,
                0.0,
                math.nan,
                round(lat_deg * 1e7),
                round(lon_deg * 1e7),
                alt_m,
                mavlink2.MAV_MISSION_TYPE_MISSION,
            )
            resend_at = min(deadline, time.monotonic() + self.transfer.timeout_s)
            while not self._mission_acks and time.monotonic() < resend_at:
                self.pump(0.05)
            if self._mission_acks:
                if self._mission_acks[0] != mavlink2.MAV_MISSION_ACCEPTED:
                    raise MissionRejected("guided goto", result_name(self._mission_acks[0]))
                return
        raise MissionTimeout(f"vehicle {self.link.system_id}: guided goto: no MISSION_ACK")

    def send_position_target(self, lat_deg: float, lon_deg: float, relative_alt_m: float) -> None:
        """Send one position-only SET_POSITION_TARGET_GLOBAL_INT (GLOBAL_RELATIVE_ALT_INT).

        ArduCopter in GUIDED holds a position target without re-sending; PX4 OFFBOARD needs it
        streamed (> 2 Hz), which is the caller's loop.
        """
        self.link.mav.set_position_target_global_int_send(
            0,
            self.link._target(),
            AUTOPILOT_COMPONENT_ID,
            mavlink2.MAV_FRAME_GLOBAL_RELATIVE_ALT_INT,
            POSITION_ONLY_TYPE_MASK,
            round(lat_deg * 1e7),
            round(lon_deg * 1e7),
            relative_alt_m,
            *(0.0,) * 8,
        )

    def wait_arrival(
        self,
        lat_deg: float,
        lon_deg: float,
        relative_alt_m: float,
        radius_m: float = DEFAULT_ARRIVAL_RADIUS_M,
        timeout_s: float = 60.0,
    ) -> float:
        """Wait until the vehicle is within radius_m of a point; return the distance then."""

        def near() -> bool:
            pos = self.position
            return pos is not None and distance_m(lat_deg, lon_deg, relative_alt_m, pos) <= radius_m

        self.wait_for(f"arrival within {radius_m} m", near, timeout_s)
        assert self.position is not None
        return distance_m(lat_deg, lon_deg, relative_alt_m, self.position)

    # -- missions --------------------------------------------------------------------------

    @property
    def home_at_seq0(self) -> bool:
        """ArduPilot keeps home as mission item 0; PX4 does not."""
        return self.personality is Personality.ARDUCOPTER

    def upload(self, plan: Plan, kinds: tuple[MissionType, ...] | None = None) -> int:
        """Upload the plan's lists (default: every list it has); return the items sent."""
        sent = 0
        for kind in kinds or plan.kinds():
            wire = to_wire(plan.items(kind), kind, self.home_at_seq0, plan.home)
            self.transfer.upload(kind, wire)
            sent += len(wire)
        return sent

    def download(self, kinds: tuple[MissionType, ...] = tuple(MissionType)) -> Plan:
        """Download lists into a Plan (home from seq 0 on ArduPilot, else HOME_POSITION)."""
        lists: dict[MissionType, tuple[Any, ...]] = {}
        home = None
        for kind in kinds:
            items, seq0_home = from_wire(self.transfer.download(kind), kind, self.home_at_seq0)
            lists[kind] = items
            home = home or seq0_home
        if home is None and MissionType.MISSION in kinds:
            home = self.request_home()
        return Plan(
            mission=lists.get(MissionType.MISSION, ()),
            fence=lists.get(MissionType.FENCE, ()),
            rally=lists.get(MissionType.RALLY, ()),
            home=home,
        )

    def clear(self, kind: MissionType | None = MissionType.MISSION) -> None:
        """Clear one list on the vehicle (None: all of them)."""
        self.transfer.clear(kind)

    def start_mission(self, timeout_s: float = 5.0) -> None:
        """Fly the uploaded mission from its current item: AUTO + MISSION_START / AUTO.MISSION."""
        self.reached.clear()
        if self.personality is Personality.PX4:
            spec = custom_mode_command(Personality.PX4, PX4_AUTO_MISSION, "SET_MODE AUTO.MISSION")
            self.link.command(spec, timeout_s)
            return
        spec = custom_mode_command(Personality.ARDUCOPTER, ARDUCOPTER_AUTO, "SET_MODE AUTO")
        self.link.command(spec, timeout_s)
        self.link.command(mission_start_command(), timeout_s)

    def wait_item_reached(self, seq: int, timeout_s: float = 60.0) -> None:
        """Wait for MISSION_ITEM_REACHED of a vehicle seq (since start_mission)."""
        self.wait_for(f"mission item {seq} reached", lambda: seq in self.reached, timeout_s)

    def wait_mission_end(self, last_seq: int, timeout_s: float = 120.0) -> None:
        """Wait until the last item is reached or MISSION_CURRENT says the mission is complete."""

        def ended() -> bool:
            return last_seq in self.reached or self.mission_state == mavlink2.MISSION_STATE_COMPLETE

        self.wait_for("mission end", ended, timeout_s)

    def close(self) -> None:
        """Stop decoding the navigator's telemetry on the link (the link stays open)."""
        if self._unsubscribe is not None:
            self._unsubscribe()
            self._unsubscribe = None
