"""`trisar mission upload|download|clear`: a vehicle's mission, fence and rally lists over MAVLink.

Files are QGroundControl `.plan` (JSON: mission, geofence, rally points) or `QGC WPL 110` text
(what MAVProxy's `wp save`, `fence save` and `rally save` write), chosen by content on upload and
by suffix on download. The transfer is the mavlink.io mission protocol, resent on timeouts;
ArduPilot vehicles get home as mission item 0 as ArduPilot keeps it. Exit codes: 0 done, 1 the
vehicle refused or did not answer, 2 a bad file or bad usage. See docs/missions.md.
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path
from typing import TYPE_CHECKING

from trisar_fleet.contract import argtypes
from trisar_fleet.contract.ports import ARDUCOPTER_PORT_BASE
from trisar_fleet.contract.signing import add_signing_argument
from trisar_gcs.cli.common import mavlink_url

if TYPE_CHECKING:
    from trisar_gcs.links.mavlink_link import MavlinkLink
    from trisar_gcs.plans import MissionType, Plan

DEFAULT_URL = f"udpin:127.0.0.1:{ARDUCOPTER_PORT_BASE}"
KIND_CHOICES = ("mission", "fence", "rally", "all")


def add_parser(sub: argparse._SubParsersAction) -> None:
    """Register `mission` and its upload, download and clear actions."""
    parser = sub.add_parser(
        "mission",
        help="upload, download or clear a vehicle's mission, fence and rally points",
        description=__doc__,
        formatter_class=argparse.RawDescriptionHelpFormatter,
        epilog="example: trisar mission upload --mavlink udpin:127.0.0.1:14550 "
        "mission_files/square.plan",
    )
    actions = parser.add_subparsers(dest="mission_action", metavar="ACTION")
    actions.required = True
    for name, text, example in (
        ("upload", "send a plan file to the vehicle", "mission_files/square.waypoints"),
        ("download", "save the vehicle's lists to a plan file", "--type all saved.plan"),
        ("clear", "empty the vehicle's list(s)", "--type fence"),
    ):
        action = actions.add_parser(
            name, help=text, description=text, epilog=f"example: trisar mission {name} {example}"
        )
        action.add_argument(
            "--mavlink",
            type=mavlink_url,
            default=DEFAULT_URL,
            metavar="URL",
            help="vehicle link, pymavlink style (udpin:HOST:PORT, udpout:, tcp:, DEVICE,BAUD; "
            "default %(default)s, vehicle 1 of `trisar fleet up`)",
        )
        action.add_argument(
            "--type",
            choices=KIND_CHOICES,
            default=None,
            help="which list (default: upload every list the file has; download all into a "
            ".plan, the mission into a text file; clear the mission)",
        )
        action.add_argument(
            "--sysid",
            type=argtypes.sysid,
            default=None,
            help="vehicle system id (default: the first heard)",
        )
        action.add_argument(
            "--timeout",
            type=argtypes.positive_float,
            default=1.5,
            help="seconds to wait for each answer before resending (default %(default)s)",
        )
        action.add_argument(
            "--retries",
            type=argtypes.nonnegative_int,
            default=5,
            help="resends before giving up (default %(default)s)",
        )
        action.add_argument(
            "--connect-timeout",
            type=argtypes.positive_float,
            default=15.0,
            help="seconds to wait for the vehicle's heartbeat (default %(default)s)",
        )
        add_signing_argument(action)
        if name != "clear":
            action.add_argument("file", type=Path, metavar="FILE", help=".plan or QGC WPL 110 file")
        action.set_defaults(run=run)


def _kinds(args: argparse.Namespace) -> tuple[MissionType, ...] | None:
    from trisar_gcs.plans import MissionType

    if args.type is None:
        return None
    return tuple(MissionType) if args.type == "all" else (MissionType[args.type.upper()],)


def run(args: argparse.Namespace) -> int:
    """Connect, transfer, print what was done."""
    from trisar_gcs.errors import MissionTimeout, ScenarioError
    from trisar_gcs.links.mavlink_link import MavlinkLink
    from trisar_gcs.plans import MissionType, is_plan_path, load_plan

    kinds = _kinds(args)
    plan = None
    if args.mission_action == "upload":
        only = kinds[0] if kinds and len(kinds) == 1 else None
        plan = load_plan(args.file, only)  # a bad file is exit 2 before any traffic
    if args.mission_action == "download" and not is_plan_path(args.file):
        if kinds is not None and len(kinds) != 1:
            raise ScenarioError(str(args.file), "--type", "a text plan file holds one list")
        kinds = kinds or (MissionType.MISSION,)
    key = args.signing_key.secret if args.signing_key else None
    with MavlinkLink(args.mavlink, system_id=args.sysid, signing_key=key) as link:
        link.wait_heartbeat(args.connect_timeout)
        try:
            done, elapsed = _transfer(args, link, plan, kinds)
        except MissionTimeout as exc:  # a keyed vehicle ignores an unkeyed link: say so
            if not link.signing_hint():
                raise
            raise MissionTimeout(f"{exc}{link.signing_hint()}") from None
    print(f"vehicle {link.system_id}: {done} in {elapsed:.2f} s", file=sys.stdout)
    return 0


def _transfer(
    args: argparse.Namespace,
    link: MavlinkLink,
    plan: Plan | None,
    kinds: tuple[MissionType, ...] | None,
) -> tuple[str, float]:
    """Do the upload, download or clear; return what was done and how long it took."""
    from trisar_gcs.links.mission_transfer import MissionTransfer
    from trisar_gcs.links.navigator import Navigator
    from trisar_gcs.plans import MissionType, save_plan

    transfer = MissionTransfer(link, timeout_s=args.timeout, retries=args.retries)
    with Navigator(link, transfer) as nav:
        started = time.perf_counter()
        if args.mission_action == "upload":
            assert plan is not None
            todo = kinds or plan.kinds()
            sent = nav.upload(plan, todo)
            what = ", ".join(f"{len(plan.items(k))} {k.label}" for k in todo)
            done = f"uploaded {what} ({sent} items on the wire)"
        elif args.mission_action == "download":
            todo = kinds or tuple(MissionType)
            got = nav.download(todo)
            save_plan(args.file, got, todo[0], link.personality.mav_autopilot)
            what = ", ".join(f"{len(got.items(k))} {k.label}" for k in todo)
            done = f"downloaded {what} to {args.file}"
        else:
            todo = kinds or (MissionType.MISSION,)
            for k in todo:  # one by one: ArduPilot has no clear of MAV_MISSION_TYPE_ALL
                nav.clear(k)
            done = "cleared " + ", ".join(k.label for k in todo)
        return done, time.perf_counter() - started
