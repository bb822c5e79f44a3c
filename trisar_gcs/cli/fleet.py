"""`trisar fleet up`: run N drone processes, print their system ids and endpoints, stop them all.

Each drone is its own process group; Ctrl-C or SIGTERM stops every one (terminate, wait, kill),
leaving no process behind. Without --zenoh-connect the command opens a Zenoh router itself (on
the default endpoint if free, else a free port) and prints it, so subscribers can join.
"""

from __future__ import annotations

import argparse
import json
import signal
import socket
import sys
import threading

from trisar_fleet.contract import argtypes
from trisar_fleet.contract.drone_options import add_fleet_arguments
from trisar_fleet.contract.zenoh_config import DEFAULT_ZENOH_ENDPOINT


def add_parser(sub: argparse._SubParsersAction) -> None:
    """Register `fleet` and its `up` action."""
    parser = sub.add_parser(
        "fleet",
        help="run a fleet of simulated drones",
        description=__doc__,
        epilog="example: trisar fleet up --count 5 --personality px4",
    )
    actions = parser.add_subparsers(dest="fleet_action", metavar="ACTION")
    actions.required = True
    up = actions.add_parser(
        "up",
        help="start N drones and keep them running until Ctrl-C",
        description=__doc__,
        epilog="example: trisar fleet up --count 3 --speedup 2",
    )
    up.add_argument(
        "--count",
        type=argtypes.int_in(1, argtypes.MAX_SYSID - 1, "count"),
        default=1,
        help="number of drones (default %(default)s)",
    )
    add_fleet_arguments(up)
    up.add_argument(
        "--zenoh-connect",
        type=argtypes.zenoh_endpoint,
        action="append",
        default=[],
        metavar="tcp/HOST:PORT",
        help=f"existing Zenoh router (default: open one, {DEFAULT_ZENOH_ENDPOINT} if free)",
    )
    up.add_argument(
        "--zenoh-listen",
        type=argtypes.zenoh_endpoint,
        default=None,
        metavar="tcp/HOST:PORT",
        help=f"where the router this command opens listens (default {DEFAULT_ZENOH_ENDPOINT} "
        "if free, else a free port)",
    )
    up.add_argument(
        "--ready-timeout",
        type=argtypes.positive_float,
        default=60.0,
        help="seconds to wait for every drone to come up (default %(default)s)",
    )
    up.add_argument("--json", action="store_true", help="print the fleet as JSON lines")
    up.set_defaults(run=run)


def _router_endpoint() -> str:
    """Return the default Zenoh endpoint if its port is free, else one on a free port."""
    host, port = DEFAULT_ZENOH_ENDPOINT.removeprefix("tcp/").rsplit(":", 1)
    with socket.socket(socket.AF_INET, socket.SOCK_STREAM) as s:
        try:
            s.bind((host, int(port)))
            return DEFAULT_ZENOH_ENDPOINT
        except OSError:
            s.bind((host, 0))
            return f"tcp/{host}:{s.getsockname()[1]}"


def run(args: argparse.Namespace) -> int:
    """Start the fleet, print it, and serve until SIGINT / SIGTERM."""
    import contextlib
    import dataclasses

    from trisar_fleet.contract.launcher import FleetLauncher, FleetSpec
    from trisar_fleet.contract.zenoh_config import ZenohMode, ZenohSettings
    from trisar_gcs.links.bus import Bus
    from trisar_gcs.progress import terminal_bar

    try:
        spec = FleetSpec(
            count=args.count,
            personality=args.personality,
            fleet=args.fleet,
            clock=args.clock,
            speedup=args.speedup,
            mavlink_host=args.mavlink_host,
            mavlink_port_base=args.mavlink_port_base,
            mavlink_out=args.mavlink_out,
            zenoh_connect=tuple(args.zenoh_connect),
            origin=args.origin,
            signing_key=args.signing_key.path if args.signing_key else None,
            link_up=args.link_up,
            link_down=args.link_down,
            link_seed=args.link_seed,
            param_file=args.param_file,
            wipe_params=args.wipe,
            vehicles_per_process=args.vehicles_per_process,
            physics_hz=args.physics_hz,
        )
    except ValueError as exc:  # before any process or router starts
        print(f"trisar fleet up: error: {exc}", file=sys.stderr, flush=True)
        return 2
    stop = threading.Event()
    previous = {s: signal.signal(s, lambda *_: stop.set()) for s in (signal.SIGINT, signal.SIGTERM)}
    try:
        with contextlib.ExitStack() as stack:
            connect = tuple(args.zenoh_connect)
            if not connect:
                endpoint = args.zenoh_listen or _router_endpoint()
                stack.enter_context(Bus(ZenohSettings(mode=ZenohMode.ROUTER, listen=(endpoint,))))
                connect = (endpoint,)
                print(f"zenoh router listening on {endpoint}", flush=True)
            spec = dataclasses.replace(spec, zenoh_connect=connect)
            bar = terminal_bar("drones up", args.count, "drone", sys.stderr)
            launcher = FleetLauncher(
                spec,
                ready_timeout_s=args.ready_timeout,
                on_ready=None if bar is None else lambda _drone: bar.update(1),
            )
            try:
                stack.enter_context(launcher)
            finally:
                if bar is not None:
                    bar.close()
            for d in launcher.drones:
                info = {
                    "sysid": d.sysid,
                    "pid": d.pid,
                    "mavlink": f"udpin:{d.gcs_host}:{d.gcs_port}",
                    "vehicle_port": d.local_port,
                    "zenoh": list(connect),
                    "fleet": args.fleet,
                }
                print(
                    json.dumps(info)
                    if args.json
                    else f"vehicle {d.sysid}: MAVLink -> udpin:{d.gcs_host}:{d.gcs_port} "
                    f"(from port {d.local_port}), state on trisar/{args.fleet}/vehicle/"
                    f"{d.sysid}/state, pid {d.pid}",
                    flush=True,
                )
            print(f"fleet {args.fleet!r} up: {args.count} drone(s); Ctrl-C to stop", flush=True)
            while not stop.wait(0.5):
                if not all(launcher.alive()):
                    print("a drone process exited; stopping the fleet", flush=True)
                    return 1
    finally:
        for sig, handler in previous.items():
            signal.signal(sig, handler)
    print("fleet stopped", flush=True)
    return 0
