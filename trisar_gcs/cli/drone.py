"""`trisar drone`: run one simulated drone process (JSBSim + autopilot behind MAVLink 2 / UDP).

Replaces this process with `python -m trisar_fleet` and the same options, so a drone never loads
the ground station and SIGINT / SIGTERM reach the drone itself.
"""

from __future__ import annotations

import argparse
import logging
import os
import sys


def add_parser(sub: argparse._SubParsersAction) -> None:
    """Register the subcommand."""
    from trisar_fleet.contract.drone_options import add_drone_arguments

    parser = sub.add_parser(
        "drone",
        help="run one simulated drone (MAVLink 2 over UDP, state on Zenoh)",
        description=__doc__,
        epilog="example: trisar drone --instance 0 --personality px4 --speedup 2",
    )
    add_drone_arguments(parser)
    parser.set_defaults(run=run)


def run(args: argparse.Namespace) -> int:
    """Exec the drone process; returns only if the exec fails."""
    from trisar_fleet.contract.drone_options import drone_argv

    level = logging.getLevelName(logging.getLogger().getEffectiveLevel())
    argv = [sys.executable, "-m", "trisar_fleet", *drone_argv(args), "--log-level", level]
    sys.stdout.flush()
    sys.stderr.flush()
    os.execv(sys.executable, argv)
    return 1  # pragma: no cover  (execv does not return)
