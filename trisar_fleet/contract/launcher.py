"""Start and stop drone processes: `python -m trisar_fleet ...`, each in its own process group.

Public (the ground station, `trisar fleet up` and the tests use it). A drone announces readiness
with one JSON line on stdout once its loop runs and its first heartbeat is out; `FleetLauncher`
waits for every line (bounded), and on stop sends SIGTERM to each group, waits, then SIGKILLs
what is left, so no process survives. The drone's command-line options are defined here once
(`add_drone_arguments`) and read by the drone's `__main__` and by `trisar drone`.
"""

from __future__ import annotations

import argparse
import contextlib
import json
import logging
import os
import select
import signal
import subprocess
import sys
import time
from collections.abc import Sequence
from dataclasses import dataclass, field
from pathlib import Path
from types import TracebackType
from typing import IO

from trisar_fleet.contract.errors import TrisarError
from trisar_fleet.contract.personality import Personality
from trisar_fleet.contract.ports import gcs_port, system_id
from trisar_fleet.contract.signing import add_signing_argument

logger = logging.getLogger(__name__)

Vec3 = tuple[float, float, float]
DEFAULT_READY_TIMEOUT_S = 30.0
DEFAULT_STOP_TIMEOUT_S = 5.0


class LaunchError(TrisarError):
    """A drone process did not come up (exited, or no readiness line in time)."""


def add_fleet_arguments(parser: argparse.ArgumentParser) -> None:
    """Register the options every drone of a fleet shares (also `trisar fleet up`'s)."""
    parser.add_argument(
        "--personality",
        choices=[p.value for p in Personality],
        default=Personality.ARDUCOPTER.value,
        help="autopilot the vehicle imitates on the wire (default %(default)s)",
    )
    parser.add_argument(
        "--fleet",
        default="default",
        help="Zenoh namespace trisar/<fleet>/... (default %(default)s)",
    )
    parser.add_argument(
        "--clock",
        choices=["realtime", "lockstep"],
        default="realtime",
        help="wall clock x speedup, or the Zenoh lockstep clock (default %(default)s)",
    )
    parser.add_argument(
        "--speedup",
        type=float,
        default=1.0,
        help="realtime: sim seconds per wall second (default %(default)s)",
    )
    parser.add_argument(
        "--mavlink-host",
        default="127.0.0.1",
        help="host the MAVLink stream(s) go to (default %(default)s)",
    )
    parser.add_argument(
        "--mavlink-port-base",
        type=int,
        default=None,
        help="GCS port of instance 0; +10 i ArduCopter, +i PX4 (default 14550 / 14540)",
    )
    parser.add_argument(
        "--origin",
        default=None,
        metavar="LAT,LON,ALT",
        help="geodetic origin of local (0,0,0), degrees and metres AMSL "
        "(default ArduPilot SITL's CMAC field)",
    )
    add_signing_argument(parser)


def add_drone_arguments(parser: argparse.ArgumentParser) -> None:
    """Register the options of one drone process (shared by `python -m trisar_fleet`)."""
    parser.add_argument(
        "--instance",
        type=int,
        default=0,
        help="0-based instance i; system id i + 1 (default %(default)s)",
    )
    add_fleet_arguments(parser)
    parser.add_argument(
        "--zenoh-connect",
        action="append",
        default=[],
        metavar="ENDPOINT",
        help="Zenoh router endpoint tcp/HOST:PORT (repeatable; none: no bus)",
    )
    parser.add_argument(
        "--spawn",
        default="0,0,0",
        metavar="X,Y,Z",
        help="start position, local ENU metres (default %(default)s)",
    )
    parser.add_argument(
        "--yaw",
        type=float,
        default=0.0,
        help="start heading, ENU radians from east (default %(default)s)",
    )
    parser.add_argument(
        "--tlog",
        default=None,
        metavar="PATH",
        help="record every MAVLink frame to this .tlog (default off)",
    )
    parser.add_argument(
        "--loop-hz",
        type=float,
        default=50.0,
        help="realtime loop rate, wall Hz (default %(default)s)",
    )
    parser.add_argument(
        "--clock-timeout",
        type=float,
        default=0.0,
        help="lockstep: exit with an error after this many wall seconds "
        "without a tick; 0 waits forever (default %(default)s)",
    )
    parser.add_argument(
        "--geofence",
        default=None,
        metavar="XMIN,YMIN,ZMIN,XMAX,YMAX,ZMAX",
        help="inclusion box, local ENU metres (ZMAX is the ceiling); FENCE_* params act on it "
        "(default none)",
    )
    parser.add_argument(
        "--parent-pid",
        type=int,
        default=None,
        help="stop when this process (the launcher) dies (default: run on)",
    )
    parser.add_argument(
        "--cpu",
        type=int,
        default=None,
        help="pin the process, every thread of it, to this CPU (default: the scheduler moves it)",
    )


def spread_cpus(offset: int = 0) -> tuple[int, ...]:
    """Return the CPUs this process may use, rotated by offset, for pinning drones in turn.

    Empty on a single CPU (nothing to spread). Pinned lockstep drones are not migrated between
    CPUs at every wake-up: on a 2-vCPU machine the 5-drone episode ran about 10 % faster.
    Parallel fleets pass different offsets so that their drones do not pile onto one CPU.
    """
    allowed = sorted(os.sched_getaffinity(0))
    if len(allowed) < 2:
        return ()
    k = offset % len(allowed)
    return tuple(allowed[k:] + allowed[:k])


def drone_argv(args: argparse.Namespace) -> list[str]:
    """Return the `python -m trisar_fleet` options that reproduce parsed drone options."""
    parser = argparse.ArgumentParser(add_help=False)
    add_drone_arguments(parser)
    argv: list[str] = []
    for action in parser._actions:
        value = getattr(args, action.dest, None)
        if value is None or value in ([], action.default):
            continue
        for item in value if isinstance(value, list) else [value]:
            argv.append(f"{action.option_strings[0]}={item}")  # "=" keeps "-3,0,0" a value
    return argv


def parse_vec3(text: str, what: str) -> Vec3:
    """Parse 'a,b,c' into three floats; raise ValueError naming the option."""
    parts = text.split(",")
    if len(parts) != 3:
        raise ValueError(f"{what} = {text!r} is not three comma-separated numbers")
    a, b, c = (float(p) for p in parts)
    return a, b, c


@dataclass(frozen=True, slots=True)
class FleetSpec:
    """How to start a fleet of N drones; instance i gets spawns[i] if given."""

    count: int
    personality: Personality = Personality.ARDUCOPTER
    fleet: str = "default"
    clock: str = "realtime"
    speedup: float = 1.0
    mavlink_host: str = "127.0.0.1"
    mavlink_port_base: int | None = None
    zenoh_connect: tuple[str, ...] = ()
    spawns: tuple[Vec3, ...] = ()
    yaws_rad: tuple[float, ...] = ()
    origin: tuple[float, float, float] | None = None
    geofence: tuple[float, float, float, float, float, float] | None = None
    tlog_dir: Path | None = None
    signing_key: Path | None = None  # a key file (contract/signing.py) every drone is given
    first_instance: int = 0
    cpus: tuple[int, ...] = ()  # drone k is pinned to cpus[k % len(cpus)]; empty: not pinned
    extra_args: tuple[str, ...] = ()
    python: str = field(default_factory=lambda: sys.executable)

    def __post_init__(self) -> None:
        if self.count < 1:
            raise ValueError(f"count = {self.count} must be >= 1")
        if self.spawns and len(self.spawns) != self.count:
            raise ValueError(f"{len(self.spawns)} spawns given for {self.count} drones")

    def instance(self, k: int) -> int:
        """Return the instance number of the k-th drone."""
        return self.first_instance + k

    def command(self, k: int) -> list[str]:
        """Return the argv that starts the k-th drone."""
        i = self.instance(k)
        argv = [
            self.python,
            "-m",
            "trisar_fleet",
            "--instance",
            str(i),
            "--personality",
            self.personality.value,
            "--fleet",
            self.fleet,
            "--clock",
            self.clock,
            "--speedup",
            repr(self.speedup),
            "--mavlink-host",
            self.mavlink_host,
        ]
        if self.mavlink_port_base is not None:
            argv += ["--mavlink-port-base", str(self.mavlink_port_base)]
        for endpoint in self.zenoh_connect:
            argv += ["--zenoh-connect", endpoint]
        if self.spawns:
            argv.append("--spawn=" + ",".join(repr(v) for v in self.spawns[k]))  # "-3,..."
        if self.yaws_rad:
            argv.append(f"--yaw={self.yaws_rad[k]!r}")
        if self.origin is not None:
            argv.append("--origin=" + ",".join(repr(v) for v in self.origin))
        if self.geofence is not None:
            argv.append("--geofence=" + ",".join(repr(v) for v in self.geofence))
        if self.tlog_dir is not None:
            argv += ["--tlog", str(self.tlog_dir / f"vehicle{system_id(i)}.tlog")]
        if self.signing_key is not None:
            argv += ["--signing-key", str(self.signing_key)]
        if self.cpus:
            argv += ["--cpu", str(self.cpus[k % len(self.cpus)])]
        argv += ["--parent-pid", str(os.getpid())]
        return argv + list(self.extra_args)


@dataclass(frozen=True, slots=True)
class DroneInfo:
    """A running drone as it announced itself."""

    instance: int
    sysid: int
    pid: int
    gcs_host: str
    gcs_port: int
    local_port: int


class FleetLauncher:
    """Runs the drones of a FleetSpec; a context manager (start on enter, stop on exit)."""

    def __init__(
        self,
        spec: FleetSpec,
        ready_timeout_s: float = DEFAULT_READY_TIMEOUT_S,
        stderr: IO[bytes] | int | None = None,
    ) -> None:
        self.spec = spec
        self.ready_timeout_s = ready_timeout_s
        self._stderr = stderr
        self.procs: list[subprocess.Popen[bytes]] = []
        self.drones: list[DroneInfo] = []

    def start(self) -> list[DroneInfo]:
        """Start every drone and wait until all announced readiness; raise LaunchError if not."""
        try:
            for k in range(self.spec.count):
                self.procs.append(
                    subprocess.Popen(
                        self.spec.command(k),
                        stdout=subprocess.PIPE,
                        stderr=self._stderr,
                        stdin=subprocess.DEVNULL,
                        start_new_session=True,
                    )
                )
            self.drones = [self._await_ready(k, p) for k, p in enumerate(self.procs)]
        except BaseException:
            self.stop()
            raise
        return self.drones

    def _await_ready(self, k: int, proc: subprocess.Popen[bytes]) -> DroneInfo:
        assert proc.stdout is not None
        deadline = time.monotonic() + self.ready_timeout_s
        instance = self.spec.instance(k)
        while True:
            remaining = deadline - time.monotonic()
            if remaining <= 0:
                raise LaunchError(
                    f"drone {instance} announced no readiness within {self.ready_timeout_s:g} s"
                )
            readable, _, _ = select.select([proc.stdout], [], [], min(remaining, 0.5))
            if not readable:
                if proc.poll() is not None:
                    raise LaunchError(
                        f"drone {instance} exited with code {proc.returncode} "
                        "before it was ready (see its log on stderr)"
                    )
                continue
            line = proc.stdout.readline()
            if not line:
                proc.wait(timeout=DEFAULT_STOP_TIMEOUT_S)
                raise LaunchError(
                    f"drone {instance} exited with code {proc.returncode} "
                    "before it was ready (see its log on stderr)"
                )
            try:
                info = json.loads(line)
            except json.JSONDecodeError:
                continue
            if info.get("ready"):
                host, port = info["mavlink_to"]
                return DroneInfo(
                    instance,
                    int(info["sysid"]),
                    proc.pid,
                    host,
                    int(port),
                    int(info["mavlink_from_port"]),
                )

    def alive(self) -> list[bool]:
        """Return, per drone, whether its process still runs."""
        return [p.poll() is None for p in self.procs]

    def stop(self, timeout_s: float = DEFAULT_STOP_TIMEOUT_S) -> list[int | None]:
        """Terminate every group, wait up to timeout_s, kill what is left; return exit codes."""
        for proc in self.procs:
            _signal_group(proc, signal.SIGTERM)
        deadline = time.monotonic() + timeout_s
        for proc in self.procs:
            try:
                proc.wait(timeout=max(0.0, deadline - time.monotonic()))
            except subprocess.TimeoutExpired:
                logger.warning("drone pid %d ignored SIGTERM; killing its group", proc.pid)
        for proc in self.procs:
            _signal_group(proc, signal.SIGKILL)  # also reaps any child the drone left behind
            if proc.poll() is None:
                proc.wait(timeout=timeout_s)
            if proc.stdout is not None:
                proc.stdout.close()
        codes = [p.returncode for p in self.procs]
        self.procs = []
        return codes

    def __enter__(self) -> FleetLauncher:
        self.start()
        return self

    def __exit__(
        self,
        exc_type: type[BaseException] | None,
        exc: BaseException | None,
        tb: TracebackType | None,
    ) -> None:
        self.stop()


def _signal_group(proc: subprocess.Popen[bytes], sig: signal.Signals) -> None:
    with contextlib.suppress(ProcessLookupError, PermissionError):
        os.killpg(proc.pid, sig)


def expected_gcs_ports(spec: FleetSpec) -> Sequence[int]:
    """Return the GCS port of every drone of a spec, by the port convention."""
    return [
        gcs_port(spec.personality, spec.instance(k), spec.mavlink_port_base)
        for k in range(spec.count)
    ]
