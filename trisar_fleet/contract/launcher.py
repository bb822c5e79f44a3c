"""Start and stop drone processes: `python -m trisar_fleet ...`, each in its own process group.

Public (the ground station, `trisar fleet up` and the tests use it). A process may run several
vehicles (`FleetSpec.vehicles_per_process` K; the default 1 is one process per drone): process p
runs vehicles pK .. pK + K - 1 of the fleet, the last one the rest. Each vehicle announces
readiness with one JSON line on its process's stdout once the loop runs and its first heartbeat
is out; `FleetLauncher` waits for every line (bounded), and on stop sends SIGTERM to each group,
waits, then SIGKILLs what is left, so no process survives. A `FleetSpec` holds typed values;
each process's argv is written by the drone's own option table (drone_options.py), the one that
parses it. The CPU policy (`spread_cpus`) sits here too: which CPU each process is pinned to.
"""

from __future__ import annotations

import contextlib
import json
import logging
import os
import select
import signal
import subprocess
import sys
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from types import TracebackType
from typing import IO

from trisar_fleet.contract.clock import DEFAULT_CLOCK, ClockMode
from trisar_fleet.contract.drone_options import Box6, drone_argv
from trisar_fleet.contract.errors import TrisarError
from trisar_fleet.contract.frames import GeodeticOrigin, Vec3
from trisar_fleet.contract.link_impairment import LinkImpairment
from trisar_fleet.contract.personality import Personality
from trisar_fleet.contract.ports import DEFAULT_MAVLINK_HOST, gcs_port, system_id
from trisar_fleet.contract.rates import DEFAULT_PHYSICS_HZ, check_physics_hz

logger = logging.getLogger(__name__)
DEFAULT_READY_TIMEOUT_S = 30.0
DEFAULT_STOP_TIMEOUT_S = 5.0
# Each process closes its links and Zenoh session on SIGTERM; 200 at once on two cores need
# more than the 5 s one needs (docs/scaling.md).
STOP_GRACE_PER_PROCESS_S = 0.05


class LaunchError(TrisarError):
    """A drone process did not come up (exited, or no readiness line in time)."""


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


@dataclass(frozen=True, slots=True)
class FleetSpec:
    """How to start a fleet of N drones; instance i gets spawns[i] if given."""

    count: int
    personality: Personality = Personality.ARDUCOPTER
    fleet: str = "default"
    clock: ClockMode = DEFAULT_CLOCK
    speedup: float = 1.0
    mavlink_host: str = DEFAULT_MAVLINK_HOST
    mavlink_port_base: int | None = None
    mavlink_out: tuple[str, int] | None = None  # one shared ground-station address
    zenoh_connect: tuple[str, ...] = ()
    spawns: tuple[Vec3, ...] = ()
    yaws_rad: tuple[float, ...] = ()
    origin: GeodeticOrigin | None = None
    geofence: Box6 | None = None
    tlog_dir: Path | None = None
    signing_key: Path | None = None  # a key file (contract/signing.py) every drone is given
    link_up: LinkImpairment | None = None  # every drone's radio (contract/link_impairment.py)
    link_down: LinkImpairment | None = None
    link_seed: int = 0
    param_file: str | None = None  # per-vehicle parameter file; {sysid} stands for the id
    wipe_params: bool = False
    first_instance: int = 0
    cpus: tuple[int, ...] = ()  # process p is pinned to cpus[p % len(cpus)]; empty: not pinned
    vehicles_per_process: int = 1
    physics_hz: float = DEFAULT_PHYSICS_HZ
    extra_args: tuple[str, ...] = ()
    python: str = field(default_factory=lambda: sys.executable)

    def __post_init__(self) -> None:
        if self.count < 1:
            raise ValueError(f"count = {self.count} must be >= 1")
        if self.spawns and len(self.spawns) != self.count:
            raise ValueError(f"{len(self.spawns)} spawns given for {self.count} drones")
        if self.vehicles_per_process < 1:
            raise ValueError(f"vehicles_per_process = {self.vehicles_per_process} must be >= 1")
        check_physics_hz(self.physics_hz)
        if self.param_file and self.count > 1 and "{sysid}" not in self.param_file:
            raise ValueError(
                f"--param-file {self.param_file!r} would be shared by {self.count} drones: "
                "put {sysid} in it (e.g. params/vehicle{sysid}.parm)"
            )

    def instance(self, k: int) -> int:
        """Return the instance number of the k-th drone."""
        return self.first_instance + k

    @property
    def processes(self) -> int:
        """Return how many processes run the fleet."""
        return -(-self.count // self.vehicles_per_process)

    def vehicles_of(self, p: int) -> range:
        """Return the drones (0-based k) process p runs."""
        k0 = p * self.vehicles_per_process
        return range(k0, min(k0 + self.vehicles_per_process, self.count))

    def command(self, p: int) -> list[str]:
        """Return the argv that starts process p (drone p when one vehicle per process)."""
        ks = self.vehicles_of(p)
        values = {
            "instance": self.instance(ks[0]),
            "vehicles_per_process": len(ks),
            "personality": self.personality,
            "fleet": self.fleet,
            "clock": self.clock,
            "speedup": self.speedup,
            "mavlink_host": self.mavlink_host,
            "mavlink_port_base": self.mavlink_port_base,
            "mavlink_out": self.mavlink_out,
            "origin": self.origin,
            "zenoh_connect": self.zenoh_connect,
            "spawn": [self.spawns[k] for k in ks] if self.spawns else None,
            "yaw": [self.yaws_rad[k] for k in ks] if self.yaws_rad else None,
            "tlog": [self.tlog_dir / f"vehicle{system_id(self.instance(k))}.tlog" for k in ks]
            if self.tlog_dir
            else None,
            "geofence": self.geofence,
            "signing_key": self.signing_key,
            "link_up": self.link_up,
            "link_down": self.link_down,
            "link_seed": self.link_seed,
            "physics_hz": self.physics_hz,
            "param_file": self.param_file,
            "wipe": self.wipe_params,
            "cpu": self.cpus[p % len(self.cpus)] if self.cpus else None,
            "parent_pid": os.getpid(),
        }
        return [self.python, "-m", "trisar_fleet", *drone_argv(values), *self.extra_args]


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
    """Runs the drones of a FleetSpec; a context manager (start on enter, stop on exit).

    `procs` holds one Popen per process, `drones` one DroneInfo per vehicle (its process's pid).
    """

    def __init__(
        self,
        spec: FleetSpec,
        ready_timeout_s: float = DEFAULT_READY_TIMEOUT_S,
        stderr: IO[bytes] | int | None = None,
        on_ready: Callable[[DroneInfo], None] | None = None,
    ) -> None:
        """`on_ready` is called with each drone as it announces readiness (progress)."""
        self.spec = spec
        self._on_ready = on_ready
        self.ready_timeout_s = ready_timeout_s
        self._stderr = stderr
        self.procs: list[subprocess.Popen[bytes]] = []
        self.drones: list[DroneInfo] = []

    def start(self) -> list[DroneInfo]:
        """Start every drone and wait until all announced readiness; raise LaunchError if not."""
        self.drones = []
        try:
            for p in range(self.spec.processes):
                self.procs.append(
                    subprocess.Popen(
                        self.spec.command(p),
                        stdout=subprocess.PIPE,
                        stderr=self._stderr,
                        stdin=subprocess.DEVNULL,
                        start_new_session=True,
                        bufsize=0,  # unbuffered: select() then sees every ready line K sends
                    )
                )
            for p, proc in enumerate(self.procs):
                for k in self.spec.vehicles_of(p):
                    self.drones.append(self._await_ready(k, proc))
                    if self._on_ready is not None:
                        self._on_ready(self.drones[-1])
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

    def process_of(self, k: int) -> subprocess.Popen[bytes]:
        """Return the process that runs drone k (killing it loses all its vehicles)."""
        return self.procs[k // self.spec.vehicles_per_process]

    def alive(self) -> list[bool]:
        """Return, per drone, whether its process still runs."""
        return [self.process_of(k).poll() is None for k in range(len(self.drones))]

    def stop(self, timeout_s: float = DEFAULT_STOP_TIMEOUT_S) -> list[int | None]:
        """Terminate every group, wait up to timeout_s (plus STOP_GRACE_PER_PROCESS_S per
        process), kill what is left; return exit codes."""
        for proc in self.procs:
            _signal_group(proc, signal.SIGTERM)
        grace_s = timeout_s + STOP_GRACE_PER_PROCESS_S * len(self.procs)
        deadline = time.monotonic() + grace_s
        for proc in self.procs:
            try:
                proc.wait(timeout=max(0.0, deadline - time.monotonic()))
            except subprocess.TimeoutExpired:
                logger.warning(
                    "drone pid %d did not stop within %.1f s of SIGTERM; killing its group",
                    proc.pid,
                    grace_s,
                )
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
