"""Autopilot personalities and the one table per personality of flight-mode numbers.

A vehicle presents itself either ArduCopter-like (HEARTBEAT.autopilot = 3, plain custom_mode
integers) or PX4-like (autopilot = 12, custom_mode = main_mode << 16 | sub_mode << 24); the ground
station reads which from the heartbeat. Numbers are those of ArduCopter's mode enum and PX4's
px4_custom_mode.h (see docs/vehicle-mavlink.md#modes); a unit test checks them
against pymavlink's own tables.
"""

from __future__ import annotations

import enum
from dataclasses import dataclass

from trisar_fleet.contract.errors import ContractError

MAV_AUTOPILOT_ARDUPILOTMEGA = 3
MAV_AUTOPILOT_PX4 = 12


class FlightMode(enum.Enum):
    """What the vehicle is doing, independent of how an autopilot numbers it."""

    MANUAL = "manual"  # sticks to attitude, throttle to thrust: ArduCopter STABILIZE, PX4 MANUAL
    ALT_HOLD = "alt_hold"  # lean from the sticks, altitude held: ArduCopter ALT_HOLD, PX4 ALTCTL
    POSCTL = "posctl"  # sticks to velocity, position held when centred: LOITER, PX4 POSCTL
    POSHOLD = "poshold"  # ArduCopter POSHOLD: sticks to lean angle, brakes and holds when centred
    GUIDED = "guided"  # external velocity setpoints: ArduCopter GUIDED, PX4 OFFBOARD
    TAKEOFF = "takeoff"
    HOLD = "hold"  # the autopilot's own hold, sticks ignored: ArduCopter BRAKE, PX4 AUTO.LOITER
    LAND = "land"
    RTL = "rtl"
    AUTO = "auto"  # flies the uploaded mission: ArduCopter AUTO, PX4 AUTO.MISSION


# The modes the hot paths test, bound once: on Python 3.11 a member read off its class
# (FlightMode.GUIDED) goes through EnumType's __getattr__ hook, as dear as a call, and every
# control period, setpoint and heartbeat tests the mode (docs/scaling.md#measured).
MODE_AUTO, MODE_TAKEOFF, MODE_GUIDED, MODE_HOLD, MODE_LAND, MODE_RTL = (
    FlightMode.AUTO,
    FlightMode.TAKEOFF,
    FlightMode.GUIDED,
    FlightMode.HOLD,
    FlightMode.LAND,
    FlightMode.RTL,
)


class Personality(enum.Enum):
    """Which real flight stack a vehicle imitates on the wire."""

    ARDUCOPTER = "arducopter"
    PX4 = "px4"

    def __str__(self) -> str:
        return self.value  # the CLI spelling, so choices=list(Personality) prints it

    @property
    def mav_autopilot(self) -> int:
        """Return HEARTBEAT.autopilot for this personality."""
        return MAV_AUTOPILOT_ARDUPILOTMEGA if self is Personality.ARDUCOPTER else MAV_AUTOPILOT_PX4

    @classmethod
    def from_mav_autopilot(cls, autopilot: int) -> Personality:
        """Read the personality from HEARTBEAT.autopilot; MAVSDK treats non-ArduPilot as PX4."""
        return cls.ARDUCOPTER if autopilot == MAV_AUTOPILOT_ARDUPILOTMEGA else cls.PX4


def px4_custom_mode(main_mode: int, sub_mode: int = 0) -> int:
    """Pack PX4's main and sub mode into HEARTBEAT.custom_mode."""
    return (main_mode << 16) | (sub_mode << 24)


PX4_MAIN_MANUAL = 1
PX4_MAIN_ALTCTL = 2
PX4_MAIN_POSCTL = 3
PX4_MAIN_STABILIZED = 7
PX4_MAIN_AUTO = 4
PX4_MAIN_OFFBOARD = 6
PX4_AUTO_TAKEOFF = 2
PX4_AUTO_LOITER = 3
PX4_AUTO_MISSION = 4
PX4_AUTO_RTL = 5
PX4_AUTO_LAND = 6


@dataclass(frozen=True, slots=True)
class ModeTable:
    """FlightMode <-> custom_mode for one personality, with the autopilot's own mode names."""

    encode: dict[FlightMode, int]
    names: dict[int, str]
    aliases: dict[int, FlightMode]

    def custom_mode(self, mode: FlightMode) -> int:
        """Return the custom_mode a heartbeat carries for this mode."""
        return self.encode[mode]

    def decode(self, custom_mode: int) -> FlightMode:
        """Return the FlightMode of a custom_mode; raise ContractError for one we do not fly."""
        for mode, number in self.encode.items():
            if number == custom_mode:
                return mode
        if custom_mode in self.aliases:
            return self.aliases[custom_mode]
        raise ContractError(f"custom_mode {custom_mode} is not a mode this vehicle flies")

    def name(self, custom_mode: int) -> str:
        """Return the autopilot's own name of a custom_mode, as pymavlink prints it."""
        return self.names.get(custom_mode, f"Mode({custom_mode})")


ARDUCOPTER_MODES = ModeTable(
    # ArduCopter takes off in GUIDED: NAV_TAKEOFF does not change the reported mode.
    # LOITER (5) is the stick-flown POSCTL; the autopilot's own hold, sticks ignored, is BRAKE.
    encode={
        FlightMode.MANUAL: 0,
        FlightMode.ALT_HOLD: 2,
        FlightMode.AUTO: 3,
        FlightMode.GUIDED: 4,
        FlightMode.TAKEOFF: 4,
        FlightMode.POSCTL: 5,
        FlightMode.RTL: 6,
        FlightMode.LAND: 9,
        FlightMode.POSHOLD: 16,
        FlightMode.HOLD: 17,
    },
    names={
        0: "STABILIZE",
        2: "ALT_HOLD",
        3: "AUTO",
        4: "GUIDED",
        5: "LOITER",
        6: "RTL",
        9: "LAND",
        16: "POSHOLD",
        17: "BRAKE",
    },
    aliases={},
)

PX4_MODES = ModeTable(
    # PX4 has no POSHOLD: a vehicle never enters it as PX4 (POSCTL decodes first).
    encode={
        FlightMode.MANUAL: px4_custom_mode(PX4_MAIN_MANUAL),
        FlightMode.ALT_HOLD: px4_custom_mode(PX4_MAIN_ALTCTL),
        FlightMode.POSCTL: px4_custom_mode(PX4_MAIN_POSCTL),
        FlightMode.POSHOLD: px4_custom_mode(PX4_MAIN_POSCTL),
        FlightMode.GUIDED: px4_custom_mode(PX4_MAIN_OFFBOARD),
        FlightMode.TAKEOFF: px4_custom_mode(PX4_MAIN_AUTO, PX4_AUTO_TAKEOFF),
        FlightMode.HOLD: px4_custom_mode(PX4_MAIN_AUTO, PX4_AUTO_LOITER),
        FlightMode.RTL: px4_custom_mode(PX4_MAIN_AUTO, PX4_AUTO_RTL),
        FlightMode.LAND: px4_custom_mode(PX4_MAIN_AUTO, PX4_AUTO_LAND),
        FlightMode.AUTO: px4_custom_mode(PX4_MAIN_AUTO, PX4_AUTO_MISSION),
    },
    names={
        px4_custom_mode(PX4_MAIN_MANUAL): "MANUAL",
        px4_custom_mode(PX4_MAIN_ALTCTL): "ALTCTL",
        px4_custom_mode(PX4_MAIN_POSCTL): "POSCTL",
        px4_custom_mode(PX4_MAIN_STABILIZED): "STABILIZED",
        px4_custom_mode(PX4_MAIN_OFFBOARD): "OFFBOARD",
        px4_custom_mode(PX4_MAIN_AUTO, PX4_AUTO_TAKEOFF): "TAKEOFF",
        px4_custom_mode(PX4_MAIN_AUTO, PX4_AUTO_LOITER): "LOITER",
        px4_custom_mode(PX4_MAIN_AUTO, PX4_AUTO_RTL): "RTL",
        px4_custom_mode(PX4_MAIN_AUTO, PX4_AUTO_LAND): "LAND",
        px4_custom_mode(PX4_MAIN_AUTO, PX4_AUTO_MISSION): "MISSION",
    },
    aliases={px4_custom_mode(PX4_MAIN_STABILIZED): FlightMode.MANUAL},  # the same on a multicopter
)


STICK_MODES = (FlightMode.MANUAL, FlightMode.ALT_HOLD, FlightMode.POSCTL, FlightMode.POSHOLD)
"""The modes flown from the sticks (docs/manual-flight.md). A tuple: the control period tests
`in` it every time, and `in` a tuple compares identities where a frozenset hashes the mode in
Python (Enum.__hash__)."""


def boot_mode(personality: Personality) -> FlightMode:
    """Return the mode after power-up: ArduCopter STABILIZE, PX4 POSCTL."""
    return FlightMode.MANUAL if personality is Personality.ARDUCOPTER else FlightMode.POSCTL


def mode_table(personality: Personality) -> ModeTable:
    """Return the mode table of a personality."""
    return ARDUCOPTER_MODES if personality is Personality.ARDUCOPTER else PX4_MODES
