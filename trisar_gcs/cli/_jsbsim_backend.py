"""The `jsbsim` backend of `trisar run`: five drone processes flown over MAVLink + Zenoh.

`open_fleet` starts a FleetStack (a Zenoh router on a free port, or a client of --zenoh-connect;
drones on the ground under the spawn ring, per-vehicle tlogs in DIR/tlogs/), and yields the
episode's MavlinkFleet; leaving the context stops every process, also on Ctrl-C or SIGTERM.
Phases and start-up go to stderr. Heavy imports stay inside the functions.
"""

from __future__ import annotations

import argparse
import os
import signal
import sys
import time
import uuid
from collections.abc import Iterator
from contextlib import closing, contextmanager
from pathlib import Path
from typing import TYPE_CHECKING, Any

from trisar_fleet.contract import argtypes
from trisar_fleet.contract.clock import ClockMode
from trisar_fleet.contract.drone_options import OPTION_BY_DEST, drone_argv, parse_vec3
from trisar_fleet.contract.frames import Vec3
from trisar_fleet.contract.personality import Personality
from trisar_fleet.contract.signing import add_signing_argument
from trisar_gcs.progress import note, terminal_bar

if TYPE_CHECKING:
    from trisar_gcs.mission.scenario import Scenario

# A lockstep drone whose ground station vanished without a word exits after this long.
ORPHAN_CLOCK_TIMEOUT_S = 30.0


def add_arguments(group: argparse._ArgumentGroup) -> None:
    """Register the jsbsim backend's options."""
    group.add_argument(
        "--clock",
        type=ClockMode,
        choices=list(ClockMode),
        default=ClockMode.LOCKSTEP,
        help="lockstep: the GCS ticks sim time (reproducible, fast); realtime: "
        "vehicles on the wall clock x --speedup (default %(default)s)",
    )
    group.add_argument(
        "--personality",
        type=Personality,
        choices=list(Personality),
        default=Personality.ARDUCOPTER,
        help="autopilot the drones imitate on the wire (default %(default)s)",
    )
    group.add_argument(
        "--speedup",
        type=argtypes.positive_float,
        default=1.0,
        help="realtime only: sim seconds per wall second (default %(default)s)",
    )
    group.add_argument(
        "--zenoh-connect",
        type=argtypes.zenoh_endpoint,
        default=None,
        metavar="tcp/HOST:PORT",
        help="join this Zenoh router instead of serving one (default: serve on "
        "a free 127.0.0.1 port)",
    )
    group.add_argument(
        "--wind",
        type=_wind,
        default=(0.0, 0.0, 0.0),
        metavar="E,N,U",
        help="steady wind, local ENU m/s (default 0,0,0)",
    )
    add_signing_argument(group)
    for dest in ("link_up", "link_down", "link_seed", "physics_hz"):  # the drones' own, one table
        OPTION_BY_DEST[dest].add_to(group)
    group.add_argument(
        "--vehicles-per-process",
        type=argtypes.positive_int,
        default=1,
        metavar="K",
        help="drones per drone process, each still its own MAVLink vehicle with its own port, "
        "system id and Zenoh keys (default 1: one process per drone)",
    )
    group.add_argument(
        "--keep-streams",
        action="store_true",
        help="leave every vehicle's MAVLink telemetry at its default rates during episodes, for "
        "another ground station on the same links (default: the streams the episode does not "
        "read are turned off from take-off to the end; docs/scaling.md#telemetry-streams)",
    )
    group.add_argument(
        "--no-tlogs",
        action="store_true",
        help="do not record per-vehicle tlogs under DIR/tlogs (default: record)",
    )


def _wind(text: str) -> Vec3:
    try:
        return parse_vec3(text, "--wind")
    except ValueError as exc:
        raise argparse.ArgumentTypeError(f"{text!r} is not E,N,U in m/s") from exc


def _drone_args(args: argparse.Namespace) -> tuple[str, ...]:
    """Drones log warnings only unless -v; lockstep orphans exit when the clock stays silent."""
    level = "INFO" if getattr(args, "verbose", 0) else "WARNING"
    lockstep = args.clock is ClockMode.LOCKSTEP
    extra = drone_argv({"clock_timeout": ORPHAN_CLOCK_TIMEOUT_S}) if lockstep else []
    return ("--log-level", level, *extra)


@contextmanager
def _sigterm_as_interrupt() -> Iterator[None]:
    """Route SIGTERM through the same path as Ctrl-C, so the drones are stopped either way."""

    def interrupt(signum: int, frame: Any) -> None:
        raise KeyboardInterrupt

    previous = signal.signal(signal.SIGTERM, interrupt)
    try:
        yield
    finally:
        signal.signal(signal.SIGTERM, previous)


@contextmanager
def open_fleet(args: argparse.Namespace, scenario: Scenario) -> Iterator[Any]:
    """Start the drone processes and yield the episode's fleet seam."""
    from trisar_gcs.stack.stack import FleetStack, StackConfig

    out: Path | None = getattr(args, "out_dir", None)
    quiet = getattr(args, "quiet", False)
    config = StackConfig.for_scenario(
        scenario,
        f"run{os.getpid()}{uuid.uuid4().hex[:6]}",
        personality=args.personality,
        clock=args.clock,
        speedup=args.speedup,
        zenoh_connect=args.zenoh_connect,
        tlog_dir=None if (out is None or args.no_tlogs) else out / "tlogs",
        drone_args=_drone_args(args),
        wind_enu_m_s=args.wind,
        signing_key=args.signing_key,
        link_up=args.link_up,
        link_down=args.link_down,
        link_seed=args.link_seed,
        vehicles_per_process=args.vehicles_per_process,
        physics_hz=args.physics_hz,
        quiet_streams=not args.keep_streams,
    )

    def say(text: str) -> None:
        if not quiet:
            note(text)

    with _sigterm_as_interrupt():
        count = len(config.spawns_enu_m)
        k = config.vehicles_per_process
        say(
            f"starting {count} drones in {-(-count // k)} processes ({args.personality}, "
            f"{args.clock})"
        )
        t0 = time.perf_counter()
        bar = None if quiet else terminal_bar("drones up", count, "drone", sys.stderr)
        try:  # start() stops whatever it started if it fails
            stack = FleetStack(config, on_drone_ready=None if bar is None else bar.update).start()
        finally:
            if bar is not None:
                bar.close()
        with closing(stack):
            say(f"fleet up in {time.perf_counter() - t0:.1f} s (zenoh {stack.endpoint})")
            fleet = stack.episode_fleet(
                [a.agent_id for a in scenario.agents], on_phase=lambda name: say(f"phase: {name}")
            )
            yield fleet
