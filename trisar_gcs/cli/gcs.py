"""`trisar gcs`: fly the mission with vehicles that are already running, given their MAVLink URLs.

Vehicle i (0-based, the i-th --mavlink) is scenario agent i and must have system id i + 1; its
state comes from the Zenoh bus (a drone process publishes it, `trisar bridge` does for any other
MAVLink vehicle). With `--clock lockstep` the GCS ticks the fleet's sim clock (a fleet started
with `trisar fleet up --clock lockstep`); `realtime` flies vehicles on their own clocks, as real
ones are. Writes DIR/episode.json like `trisar run`.
"""

from __future__ import annotations

import argparse
from pathlib import Path

from trisar_fleet.contract import argtypes
from trisar_fleet.contract.clock import DEFAULT_CLOCK, ClockMode
from trisar_gcs.cli.common import mavlink_url

DEFAULT_SEED = 1


def add_parser(sub: argparse._SubParsersAction) -> None:
    """Register the subcommand."""
    from trisar_fleet.contract.signing import add_signing_argument
    from trisar_gcs.episode.variants import DEFAULT_VARIANT, variant_names

    parser = sub.add_parser(
        "gcs",
        help="fly the mission with running vehicles given their MAVLink URLs",
        description=__doc__,
        formatter_class=argparse.RawDescriptionHelpFormatter,
        epilog="example: trisar gcs --fleet demo --zenoh-connect tcp/127.0.0.1:7447 "
        "--mavlink udpin:127.0.0.1:14550 --mavlink udpin:127.0.0.1:14560 ... --out runs/g",
    )
    parser.add_argument(
        "--mavlink",
        type=mavlink_url,
        action="append",
        required=True,
        metavar="URL",
        help="vehicle link udpin:HOST:PORT, udpout:HOST:PORT, tcp:HOST:PORT or DEVICE,BAUD, "
        "one per vehicle in agent order (repeatable)",
    )
    parser.add_argument(
        "--scenario",
        type=Path,
        default=None,
        metavar="FILE",
        help="mission file (default the shipped metropolis)",
    )
    parser.add_argument(
        "--variant",
        choices=variant_names(),
        default=DEFAULT_VARIANT,
        help="ablation cell or ALLOCATOR+AVOIDANCE (default %(default)s)",
    )
    parser.add_argument(
        "--seed",
        type=argtypes.seed,
        default=DEFAULT_SEED,
        help="episode seed (default %(default)s)",
    )
    parser.add_argument(
        "--fleet",
        default="default",
        help="Zenoh namespace trisar/<fleet>/... (default %(default)s)",
    )
    where = parser.add_mutually_exclusive_group()
    where.add_argument(
        "--zenoh-connect",
        type=argtypes.zenoh_endpoint,
        default=None,
        metavar="tcp/HOST:PORT",
        help="join this Zenoh router (default: serve one, see --zenoh-listen)",
    )
    where.add_argument(
        "--zenoh-listen",
        type=argtypes.zenoh_endpoint,
        default=None,
        metavar="tcp/HOST:PORT",
        help="serve the Zenoh router here (default tcp/127.0.0.1:7447)",
    )
    parser.add_argument(
        "--clock",
        type=ClockMode,
        choices=list(ClockMode),
        default=DEFAULT_CLOCK,
        help="realtime: 10 Hz wall; lockstep: tick the fleet's sim clock (default %(default)s)",
    )
    parser.add_argument(
        "--out",
        type=Path,
        default=Path("runs/gcs"),
        metavar="DIR",
        help="output directory (default %(default)s)",
    )
    parser.add_argument(
        "--no-land",
        action="store_true",
        help="leave the vehicles hovering at the end (default: land)",
    )
    parser.add_argument("--no-plot", action="store_true", help="skip the PNG")
    add_signing_argument(parser)
    parser.set_defaults(run=run)


def run(args: argparse.Namespace) -> int:
    """Attach to the vehicles, fly one episode, write its record."""
    from trisar_gcs.backends import BACKENDS
    from trisar_gcs.cli._episode_progress import episode_progress
    from trisar_gcs.cli.run import summary_line
    from trisar_gcs.episode.loop import run_episode
    from trisar_gcs.episode.outputs import write_episode
    from trisar_gcs.episode.variants import Variant
    from trisar_gcs.mission.scenario import default_scenario_path, load_scenario

    scenario = load_scenario(args.scenario or default_scenario_path())
    quiet = getattr(args, "quiet", False)
    with (
        BACKENDS["mavlink"].open_fleet(args, scenario) as fleet,
        episode_progress(quiet, scenario.thresholds.max_steps) as progress,
    ):
        result = run_episode(
            scenario,
            Variant.parse(args.variant),
            args.seed,
            fleet,
            backend=f"mavlink-{args.clock}",
            progress=progress,
        )
    path = write_episode(result, args.out, plot=not args.no_plot)
    print(summary_line(result.record.to_dict(), path))
    return 0
