"""`trisar bridge`: put any MAVLink vehicle on the Zenoh fleet bus from its telemetry.

For a vehicle with no Zenoh of its own (a real autopilot, ArduPilot or PX4 SITL), publishes its
state on trisar/<fleet>/vehicle/<sysid>/state and holds its liveliness token while heartbeats
come (dropped after 3 s without one), so `trisar gcs` flies it like a project drone. Positions
are local ENU about --origin (from GLOBAL_POSITION_INT), or the vehicle's LOCAL_POSITION_NED
frame when no origin is given. Prints one line once the vehicle is heard; runs until SIGINT or
SIGTERM.
"""

from __future__ import annotations

import argparse
import signal
import threading
import time
from typing import Any

from trisar_fleet.contract import argtypes
from trisar_fleet.contract.drone_options import parse_origin
from trisar_gcs.cli.common import mavlink_url

HEARTBEAT_LOST_S = 3.0
POSITION_RATE_HZ = 10.0


def add_parser(sub: argparse._SubParsersAction) -> None:
    """Register the subcommand."""
    from trisar_fleet.contract.signing import add_signing_argument

    parser = sub.add_parser(
        "bridge",
        help="publish a MAVLink vehicle's telemetry on the Zenoh fleet bus",
        description=__doc__,
        formatter_class=argparse.RawDescriptionHelpFormatter,
        epilog="example: trisar bridge --mavlink udpin:127.0.0.1:14550 --fleet demo "
        "--zenoh-connect tcp/127.0.0.1:7447 --origin=-35.363261,149.16523,584",
    )
    parser.add_argument(
        "--mavlink",
        type=mavlink_url,
        required=True,
        metavar="URL",
        help="vehicle link udpin:HOST:PORT, udpout:HOST:PORT, tcp:HOST:PORT or DEVICE,BAUD",
    )
    parser.add_argument(
        "--fleet",
        default="default",
        help="Zenoh namespace trisar/<fleet>/... (default %(default)s)",
    )
    parser.add_argument(
        "--zenoh-connect",
        type=argtypes.zenoh_endpoint,
        default="tcp/127.0.0.1:7447",
        metavar="tcp/HOST:PORT",
        help="Zenoh router to join (default %(default)s)",
    )
    parser.add_argument(
        "--origin",
        type=argtypes.argtype(parse_origin, "origin"),
        default=None,
        metavar="LAT,LON,ALT",
        help="mission origin, degrees and m AMSL (default: the vehicle's LOCAL_POSITION_NED frame)",
    )
    parser.add_argument(
        "--connect-timeout",
        type=argtypes.positive_float,
        default=30.0,
        help="seconds to wait for the first heartbeat (default %(default)s)",
    )
    add_signing_argument(parser)
    parser.set_defaults(run=run)


def run(args: argparse.Namespace) -> int:
    """Bridge until interrupted."""
    from trisar_fleet.contract.zenoh_config import ZenohSettings
    from trisar_gcs.links.bus import Bus
    from trisar_gcs.links.mavlink_link import TELEMETRY_MSG_IDS, MavlinkLink

    stop = threading.Event()
    previous = {s: signal.signal(s, lambda *_: stop.set()) for s in (signal.SIGINT, signal.SIGTERM)}
    inbox: list[Any] = []
    try:
        with (
            Bus(ZenohSettings(connect=(args.zenoh_connect,))) as bus,
            MavlinkLink(
                args.mavlink,
                extra_msg_ids=TELEMETRY_MSG_IDS,
                on_message=inbox.append,
                signing_key=args.signing_key.secret if args.signing_key else None,
            ) as link,
        ):
            _bridge(args, bus, link, inbox, stop)
    finally:
        for sig, handler in previous.items():
            signal.signal(sig, handler)
    return 0


def _bridge(
    args: argparse.Namespace, bus: Any, link: Any, inbox: list[Any], stop: threading.Event
) -> None:
    """Publish one sample per position fix; hold the token only while heartbeats are fresh."""
    from trisar_gcs.links.bridge import TelemetryAssembler
    from trisar_gcs.links.bus import StatePublisher
    from trisar_gcs.links.mavlink_link import (
        GLOBAL_POSITION_INT_ID,
        LOCAL_POSITION_NED_ID,
        message_interval_command,
    )

    beat = link.wait_heartbeat(args.connect_timeout)
    assembler = TelemetryAssembler(beat.system_id, args.origin)
    position = GLOBAL_POSITION_INT_ID if args.origin is not None else LOCAL_POSITION_NED_ID
    link.send_command(message_interval_command(position, POSITION_RATE_HZ))
    print(
        f"bridging vehicle {beat.system_id} ({beat.personality.value}) from {link.url} "
        f"to fleet {args.fleet}",
        flush=True,
    )
    publisher: StatePublisher | None = None
    try:
        while not stop.is_set():
            link.poll(0.1)
            fresh = time.monotonic() - link.last_heartbeat_s <= HEARTBEAT_LOST_S
            if fresh and publisher is None:
                publisher = StatePublisher(bus, args.fleet, beat.system_id)
            elif not fresh and publisher is not None:
                publisher.close()
                publisher = None
            assembler.set_mode(link.heartbeat.mode)
            for msg in inbox:
                state = assembler.take(msg)
                if state is not None and publisher is not None:
                    publisher.publish(state)
            inbox.clear()
    finally:
        if publisher is not None:
            publisher.close()
