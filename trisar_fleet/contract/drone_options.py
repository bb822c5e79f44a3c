"""The drone process's options, as one table: it builds the drone's parser and the launcher's argv.

Each `DroneOption` row names the flag, how its text parses into a typed value (`parse`, given to
argparse as `type=`) and how a value is written back (`render`), its default, help and whether
every drone of a fleet shares it (`trisar fleet up` offers those). `add_drone_arguments` and
`add_fleet_arguments` register rows on a parser; `drone_argv(values)` writes the argv that
parses back to the same values, one `--flag=value` per non-default (the "=" keeps "-3,0,0" a
value). So an option is added in one place, and the parser and the launcher cannot disagree.
Rows marked `per_vehicle` (spawn, yaw, tlog) are given once per vehicle of the process, in order,
or not at all (every vehicle takes the default): a process may run several vehicles
(`--vehicles-per-process`).
Pure: argparse and the contract's types only.
"""

from __future__ import annotations

import argparse
import math
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from trisar_fleet.contract import argtypes
from trisar_fleet.contract.argtypes import argtype
from trisar_fleet.contract.clock import DEFAULT_CLOCK, ClockMode
from trisar_fleet.contract.frames import GeodeticOrigin, Vec3
from trisar_fleet.contract.link_impairment import LinkImpairment
from trisar_fleet.contract.personality import Personality
from trisar_fleet.contract.ports import DEFAULT_MAVLINK_HOST
from trisar_fleet.contract.rates import DEFAULT_PHYSICS_HZ
from trisar_fleet.contract.serial_port import parse_serial
from trisar_fleet.contract.signing import SIGNING_KEY_HELP, signing_key_arg

DEFAULT_LOOP_HZ = 50.0
Box6 = tuple[float, float, float, float, float, float]


def floats(text: str, count: int, what: str) -> tuple[float, ...]:
    """Parse `count` comma-separated numbers; raise ValueError naming the option."""
    parts = text.split(",")
    try:
        values = tuple(float(p) for p in parts)
    except ValueError:
        values = ()
    if len(values) != count:
        raise ValueError(f"{what} = {text!r} is not {count} comma-separated numbers")
    if not all(map(math.isfinite, values)):
        raise ValueError(f"{what} = {text!r} holds a value that is not finite")
    return values


def parse_vec3(text: str, what: str = "value") -> Vec3:
    """Parse 'a,b,c' into three floats; raise ValueError naming the option."""
    a, b, c = floats(text, 3, what)
    return a, b, c


def parse_origin(text: str) -> GeodeticOrigin:
    """Parse 'LAT,LON,ALT' (degrees, metres AMSL) into a GeodeticOrigin."""
    return GeodeticOrigin(*floats(text, 3, "--origin"))


def parse_box(text: str) -> Box6:
    """Parse 'XMIN,YMIN,ZMIN,XMAX,YMAX,ZMAX' (local ENU m)."""
    return floats(text, 6, "--geofence")  # type: ignore[return-value]


def parse_address(text: str) -> tuple[str, int]:
    """Parse 'HOST:PORT' (a UDP address)."""
    host, sep, port = text.rpartition(":")
    if not sep or not host or not port.isdigit() or not 0 < int(port) < 65536:
        raise ValueError(f"--mavlink-out = {text!r} is not HOST:PORT")
    return host, int(port)


def parse_param_file(text: str) -> str:
    """Check a --param-file path; `{sysid}` in it stands for the vehicle's system id."""
    try:
        resolved = text.format(sysid=1)
    except (KeyError, IndexError, ValueError):
        raise ValueError(
            f"--param-file = {text!r}: only {{sysid}} may stand in braces "
            "(e.g. params/vehicle{sysid}.parm)"
        ) from None
    if not resolved.strip() or resolved.endswith("/"):
        raise ValueError(f"--param-file = {text!r} names no file")
    return text


def _numbers(values: Sequence[float]) -> str:
    return ",".join(repr(float(v)) for v in values)


def _render_origin(o: GeodeticOrigin) -> str:
    return _numbers((o.lat_deg, o.lon_deg, o.alt_m))


@dataclass(frozen=True, slots=True)
class DroneOption:
    """One option of the drone process (see the module docstring)."""

    flag: str
    parse: Callable[[str], Any]
    default: Any
    help: str
    render: Callable[[Any], str] = str
    metavar: str | None = None
    choices: tuple[Any, ...] | None = None
    repeat: bool = False
    fleet_wide: bool = False
    per_vehicle: bool = False  # one value per vehicle of the process (a list; see module doc)
    switch: bool = False  # a flag without a value (store_true); parse is unused

    @property
    def dest(self) -> str:
        """The attribute name on the parsed namespace (argparse's, from the flag)."""
        return self.flag.removeprefix("--").replace("-", "_")

    def add_to(self, parser: argparse.ArgumentParser | argparse._ArgumentGroup) -> None:
        """Register this option."""
        if self.switch:
            parser.add_argument(self.flag, action="store_true", help=self.help)
            return
        kwargs: dict[str, Any] = {
            "type": self.parse,
            "help": self.help,
            "metavar": self.metavar,
            "choices": self.choices,
        }
        if self.repeat or self.per_vehicle:
            kwargs.update(action="append", default=[])
        else:
            kwargs["default"] = self.default
        parser.add_argument(self.flag, **kwargs)

    def argv(self, value: Any) -> list[str]:
        """Return the argv items giving this value; none for the default."""
        if self.switch:
            return [self.flag] if value else []
        if self.per_vehicle and all(v is None or v == self.default for v in value or ()):
            return []  # every vehicle takes the default
        if self.repeat or self.per_vehicle:
            return [f"{self.flag}={self.render(v)}" for v in value or ()]
        if value is None or value == self.default:
            return []
        return [f"{self.flag}={self.render(value)}"]


DRONE_OPTIONS: tuple[DroneOption, ...] = (
    DroneOption(
        "--instance",
        argtypes.instance,
        0,
        "0-based instance i; system id i + 1 (default %(default)s)",
    ),
    DroneOption(
        "--vehicles-per-process",
        argtypes.positive_int,
        1,
        "vehicles this process runs in one loop: instances i .. i + K - 1, each with its own "
        "MAVLink endpoint, system id and Zenoh keys (default %(default)s)",
        metavar="K",
        fleet_wide=True,
    ),
    DroneOption(
        "--personality",
        Personality,
        Personality.ARDUCOPTER,
        "autopilot the vehicle imitates on the wire (default %(default)s)",
        choices=tuple(Personality),
        fleet_wide=True,
    ),
    DroneOption(
        "--fleet",
        str,
        "default",
        "Zenoh namespace trisar/<fleet>/... (default %(default)s)",
        fleet_wide=True,
    ),
    DroneOption(
        "--clock",
        ClockMode,
        DEFAULT_CLOCK,
        "realtime: wall clock x --speedup; lockstep: the Zenoh lockstep clock "
        "(default %(default)s)",
        choices=tuple(ClockMode),
        fleet_wide=True,
    ),
    DroneOption(
        "--speedup",
        argtypes.positive_float,
        1.0,
        "realtime: sim seconds per wall second (default %(default)s)",
        render=repr,
        fleet_wide=True,
    ),
    DroneOption(
        "--mavlink-host",
        str,
        DEFAULT_MAVLINK_HOST,
        "host the MAVLink stream(s) go to (default %(default)s)",
        fleet_wide=True,
    ),
    DroneOption(
        "--mavlink-port-base",
        argtypes.port,
        None,
        "GCS port of instance 0; +10 i ArduCopter, +i PX4 (default 14550 / 14540)",
        fleet_wide=True,
    ),
    DroneOption(
        "--mavlink-out",
        argtype(parse_address, "address"),
        None,
        "also send every vehicle's stream to this one shared ground-station address, "
        "replies going back to each vehicle (e.g. 127.0.0.1:14550 for QGroundControl; "
        "default none)",
        render=lambda a: f"{a[0]}:{a[1]}",
        metavar="HOST:PORT",
        fleet_wide=True,
    ),
    DroneOption(
        "--origin",
        argtype(parse_origin, "origin"),
        None,
        "geodetic origin of local (0,0,0), degrees and metres AMSL "
        "(default ArduPilot SITL's CMAC field)",
        render=_render_origin,
        metavar="LAT,LON,ALT",
        fleet_wide=True,
    ),
    DroneOption(
        "--signing-key",
        signing_key_arg,
        None,
        SIGNING_KEY_HELP,
        metavar="FILE",
        fleet_wide=True,
    ),
    DroneOption(
        "--serial",
        argtype(parse_serial, "serial link"),
        None,
        "speak MAVLink over this serial device instead of UDP, as a flight controller's "
        "telemetry port: DEVICE,BAUD (e.g. /dev/ttyUSB0,57600; default: UDP)",
        render=lambda s: f"{s[0]},{s[1]}",
        metavar="DEVICE,BAUD",
    ),
    DroneOption(
        "--link-up",
        argtype(LinkImpairment.parse, "link impairment"),
        None,
        "impair the MAVLink radio from ground to vehicle: loss=P,latency_ms=T,jitter_ms=J,"
        "baud=B, any subset (e.g. loss=0.1,latency_ms=100 or baud=57600; default: perfect)",
        render=LinkImpairment.render,
        metavar="SPEC",
        fleet_wide=True,
    ),
    DroneOption(
        "--link-down",
        argtype(LinkImpairment.parse, "link impairment"),
        None,
        "impair the MAVLink radio from vehicle to ground, as --link-up (default: perfect)",
        render=LinkImpairment.render,
        metavar="SPEC",
        fleet_wide=True,
    ),
    DroneOption(
        "--link-seed",
        argtypes.seed,
        0,
        "seed of the radio's losses and jitter (default %(default)s)",
        fleet_wide=True,
    ),
    DroneOption(
        "--param-file",
        argtype(parse_param_file, "param file"),
        None,
        "keep the vehicle's parameters in this file (ArduPilot .parm lines NAME VALUE), "
        "read at start and rewritten on every PARAM_SET, as SITL's eeprom.bin; {sysid} in "
        "the path stands for the system id (a fleet needs it; default: not kept)",
        metavar="PATH",
        fleet_wide=True,
    ),
    DroneOption(
        "--wipe",
        str,
        False,
        "start from the default parameters, discarding the --param-file's (as SITL's -w)",
        fleet_wide=True,
        switch=True,
    ),
    DroneOption(
        "--zenoh-connect",
        argtypes.zenoh_endpoint,
        (),
        "Zenoh router endpoint tcp/HOST:PORT (repeatable; none: no bus)",
        metavar="ENDPOINT",
        repeat=True,
    ),
    DroneOption(
        "--spawn",
        argtype(lambda t: parse_vec3(t, "--spawn"), "spawn"),
        (0.0, 0.0, 0.0),
        "start position, local ENU metres; once per vehicle of the process (default 0,0,0)",
        render=_numbers,
        metavar="X,Y,Z",
        per_vehicle=True,
    ),
    DroneOption(
        "--yaw",
        argtypes.finite_float,
        0.0,
        "start heading, ENU radians from east; once per vehicle of the process "
        "(default %(default)s)",
        render=repr,
        per_vehicle=True,
    ),
    DroneOption(
        "--tlog",
        Path,
        None,
        "record every MAVLink frame to this .tlog; once per vehicle of the process (default off)",
        metavar="PATH",
        per_vehicle=True,
    ),
    DroneOption(
        "--physics-hz",
        argtypes.physics_rate,
        DEFAULT_PHYSICS_HZ,
        "JSBSim steps per second, a whole multiple of the 50 Hz autopilot; 100 halves the "
        "physics' CPU for some fidelity (docs/scaling.md#physics-rate; default %(default)s)",
        render=repr,
        metavar="HZ",
        fleet_wide=True,
    ),
    DroneOption(
        "--loop-hz",
        argtypes.float_in(1.0, 1000.0, name="rate"),
        DEFAULT_LOOP_HZ,
        "realtime loop rate, wall Hz (default %(default)s)",
        render=repr,
    ),
    DroneOption(
        "--clock-timeout",
        argtypes.nonnegative_float,
        0.0,
        "lockstep: exit with an error after this many wall seconds without a tick; "
        "0 waits forever (default %(default)s)",
        render=repr,
    ),
    DroneOption(
        "--geofence",
        argtype(parse_box, "geofence"),
        None,
        "inclusion box, local ENU metres (ZMAX is the ceiling); FENCE_* params act on it "
        "(default none)",
        render=_numbers,
        metavar="XMIN,YMIN,ZMIN,XMAX,YMAX,ZMAX",
    ),
    DroneOption(
        "--parent-pid",
        argtypes.positive_int,
        None,
        "stop when this process (the launcher) dies (default: run on)",
    ),
    DroneOption(
        "--cpu",
        argtypes.nonnegative_int,
        None,
        "pin the process, every thread of it, to this CPU (default: the scheduler moves it)",
    ),
)
OPTION_BY_DEST: dict[str, DroneOption] = {o.dest: o for o in DRONE_OPTIONS}


def add_fleet_arguments(parser: argparse.ArgumentParser | argparse._ArgumentGroup) -> None:
    """Register the options every drone of a fleet shares (also `trisar fleet up`'s)."""
    for option in DRONE_OPTIONS:
        if option.fleet_wide:
            option.add_to(parser)


def add_drone_arguments(parser: argparse.ArgumentParser | argparse._ArgumentGroup) -> None:
    """Register every option of one drone process (`python -m trisar_fleet`, `trisar drone`)."""
    for option in DRONE_OPTIONS:
        option.add_to(parser)


def drone_argv(values: Mapping[str, Any] | argparse.Namespace) -> list[str]:
    """Return the drone options giving these values (by dest); other keys are ignored.

    Accepts a parsed namespace too, so `trisar drone` passes its options on unchanged.
    """
    given = vars(values) if isinstance(values, argparse.Namespace) else values
    argv: list[str] = []
    for option in DRONE_OPTIONS:
        if option.dest in given:
            argv += option.argv(given[option.dest])
    return argv
