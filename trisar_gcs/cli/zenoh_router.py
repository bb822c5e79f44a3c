"""`trisar zenoh-router`: a Python Zenoh session in router mode, where no zenohd is installed.

Drones, ground stations and recorders on any host join it as clients (`--zenoh-connect`).
Prints one line `listening on ENDPOINT` on stdout once the session is open, then serves until
SIGINT or SIGTERM.
"""

from __future__ import annotations

import argparse
import signal
import threading

from trisar_fleet.contract import argtypes
from trisar_fleet.contract.zenoh_config import DEFAULT_ZENOH_ENDPOINT


def add_parser(sub: argparse._SubParsersAction) -> None:
    """Register the subcommand."""
    parser = sub.add_parser(
        "zenoh-router",
        help="serve a Zenoh router for fleets across processes and hosts",
        description=__doc__,
        epilog="example: trisar zenoh-router --listen tcp/0.0.0.0:7447",
    )
    parser.add_argument(
        "--listen",
        type=argtypes.zenoh_endpoint,
        action="append",
        default=None,
        metavar="tcp/HOST:PORT",
        help=f"endpoint to listen on, repeatable (default {DEFAULT_ZENOH_ENDPOINT})",
    )
    parser.add_argument(
        "--connect",
        type=argtypes.zenoh_endpoint,
        action="append",
        default=[],
        metavar="tcp/HOST:PORT",
        help="another router to link with, repeatable (default none)",
    )
    parser.set_defaults(run=run)


def run(args: argparse.Namespace) -> int:
    """Open the router session and serve until interrupted."""
    from trisar_fleet.contract.zenoh_config import ZenohMode, ZenohSettings
    from trisar_gcs.links.bus import Bus

    listen = tuple(args.listen or (DEFAULT_ZENOH_ENDPOINT,))
    settings = ZenohSettings(mode=ZenohMode.ROUTER, listen=listen, connect=tuple(args.connect))
    stop = threading.Event()
    previous = {s: signal.signal(s, lambda *_: stop.set()) for s in (signal.SIGINT, signal.SIGTERM)}
    try:
        with Bus(settings):
            print(f"listening on {' '.join(listen)}", flush=True)
            while not stop.wait(1.0):
                pass
    finally:
        for sig, handler in previous.items():
            signal.signal(sig, handler)
    return 0
