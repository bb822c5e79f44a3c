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
from contextlib import contextmanager
from pathlib import Path
from typing import TYPE_CHECKING, Any

from trisar_fleet.contract.signing import add_signing_argument

if TYPE_CHECKING:
    from trisar_gcs.mission.scenario import Scenario

# A lockstep drone whose ground station vanished without a word exits after this long.
ORPHAN_CLOCK_TIMEOUT_S = 30.0


def add_arguments(group: argparse._ArgumentGroup) -> None:
    """Register the jsbsim backend's options."""
    group.add_argument(
        "--clock",
        choices=("lockstep", "realtime"),
        default="lockstep",
        help="lockstep: the GCS ticks sim time (reproducible, fast); realtime: "
        "vehicles on the wall clock x --speedup (default %(default)s)",
    )
    group.add_argument(
        "--personality",
        choices=("arducopter", "px4"),
        default="arducopter",
        help="autopilot the drones imitate on the wire (default %(default)s)",
    )
    group.add_argument(
        "--speedup",
        type=float,
        default=1.0,
        help="realtime only: sim seconds per wall second (default %(default)s)",
    )
    group.add_argument(
        "--zenoh-connect",
        default=None,
        metavar="tcp/HOST:PORT",
        help="join this Zenoh router instead of serving one (default: serve on "
        "a free 127.0.0.1 port)",
    )
    group.add_argument(
        "--wind",
        type=_vec3,
        default=(0.0, 0.0, 0.0),
        metavar="E,N,U",
        help="steady wind, local ENU m/s (default 0,0,0)",
    )
    add_signing_argument(group)
    group.add_argument(
        "--no-tlogs",
        action="store_true",
        help="do not record per-vehicle tlogs under DIR/tlogs (default: record)",
    )


def _vec3(text: str) -> tuple[float, float, float]:
    try:
        e, n, u = (float(x) for x in text.split(","))
    except ValueError as exc:
        raise argparse.ArgumentTypeError(f"{text!r} is not E,N,U in m/s") from exc
    return e, n, u


def _drone_args(args: argparse.Namespace, lockstep: bool) -> tuple[str, ...]:
    """Drones log warnings only unless -v; lockstep orphans exit when the clock stays silent."""
    level = "INFO" if getattr(args, "verbose", 0) else "WARNING"
    extra = ("--clock-timeout", str(ORPHAN_CLOCK_TIMEOUT_S)) if lockstep else ()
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
    from trisar_fleet.contract.personality import Personality
    from trisar_gcs.stack.stack import FleetStack, StackConfig

    out: Path | None = getattr(args, "out_dir", None)
    quiet = getattr(args, "quiet", False)
    lockstep = args.clock == "lockstep"
    config = StackConfig(
        fleet=f"run{os.getpid()}{uuid.uuid4().hex[:6]}",
        spawns_enu_m=tuple((a.spawn_enu_m[0], a.spawn_enu_m[1], 0.0) for a in scenario.agents),
        origin=scenario.origin,
        personality=Personality(args.personality),
        lockstep=lockstep,
        speedup=args.speedup,
        dt_s=scenario.thresholds.dt_s,
        zenoh_connect=args.zenoh_connect,
        tlog_dir=None if (out is None or args.no_tlogs) else out / "tlogs",
        drone_args=_drone_args(args, lockstep),
        wind_enu_m_s=args.wind,
        signing_key=args.signing_key,
    )

    def say(text: str) -> None:
        if not quiet:
            print(text, file=sys.stderr, flush=True)

    with _sigterm_as_interrupt():
        say(
            f"starting {len(config.spawns_enu_m)} drone processes ({args.personality}, "
            f"{args.clock})"
        )
        t0 = time.perf_counter()
        with FleetStack(config) as stack:
            say(f"fleet up in {time.perf_counter() - t0:.1f} s (zenoh {stack.endpoint})")
            fleet = stack.episode_fleet(
                [a.agent_id for a in scenario.agents], on_phase=lambda name: say(f"phase: {name}")
            )
            yield fleet
