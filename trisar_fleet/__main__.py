"""`python -m trisar_fleet`: run one drone process (what the launcher and `trisar drone` start),
flying --vehicles-per-process K vehicles (default 1), instances --instance .. --instance + K - 1.

Exit codes: 0 stopped by SIGINT/SIGTERM, 1 the run failed (e.g. the lockstep clock stopped past
--clock-timeout), 2 bad options.
"""

from __future__ import annotations

import argparse
import logging
import signal
import sys
import threading
from pathlib import Path
from typing import TYPE_CHECKING, Any

from trisar_fleet.contract import argtypes
from trisar_fleet.contract.drone_options import add_drone_arguments
from trisar_fleet.contract.errors import TrisarError
from trisar_fleet.contract.frames import DEFAULT_ORIGIN
from trisar_fleet.contract.link_impairment import PERFECT_LINK
from trisar_fleet.vehicle.types import Geofence

if TYPE_CHECKING:
    from trisar_fleet.drone import DroneConfig

EXIT_OK = 0
EXIT_FAILED = 1
EXIT_USAGE = 2


def build_parser() -> argparse.ArgumentParser:
    """Return the drone's parser (options shared with `trisar drone`)."""
    parser = argtypes.OneLineParser(
        prog="python -m trisar_fleet",
        description="One simulated quadcopter: JSBSim + autopilot behind MAVLink 2 over UDP.",
        epilog="example: python -m trisar_fleet --instance 0 --personality px4 --speedup 2",
    )
    add_drone_arguments(parser)
    parser.add_argument(
        "--log-level",
        type=argtypes.log_level,
        default="INFO",
        help="log level (default %(default)s)",
    )
    return parser


def _per_vehicle(args: argparse.Namespace, dest: str, k: int, default: Any) -> Any:
    """Return vehicle k's value of a per-vehicle option (given once per vehicle, or never)."""
    values = getattr(args, dest)
    if not values:
        return default
    if len(values) != args.vehicles_per_process:
        flag = "--" + dest.replace("_", "-")
        raise ValueError(
            f"{flag} given {len(values)} times for {args.vehicles_per_process} vehicles "
            "(once per vehicle, or not at all)"
        )
    return values[k]


def configs_from_args(args: argparse.Namespace) -> list[DroneConfig]:
    """Return one DroneConfig per vehicle the options describe (typed by the option table)."""
    if args.serial and args.vehicles_per_process > 1:
        raise ValueError("--serial carries one vehicle: use --vehicles-per-process 1")
    if args.param_file and args.vehicles_per_process > 1 and "{sysid}" not in args.param_file:
        raise ValueError("--param-file for several vehicles needs {sysid} in its path")
    if args.instance + args.vehicles_per_process - 1 > argtypes.MAX_SYSID - 2:
        raise ValueError(
            f"instances {args.instance}..{args.instance + args.vehicles_per_process - 1} "
            f"go past the last system id {argtypes.MAX_SYSID - 1}"
        )
    return [config_from_args(args, k) for k in range(args.vehicles_per_process)]


def config_from_args(args: argparse.Namespace, k: int = 0) -> DroneConfig:
    """Return the DroneConfig of the process's k-th vehicle."""
    from trisar_fleet.drone import DroneConfig

    box = args.geofence
    return DroneConfig(
        instance=args.instance + k,
        personality=args.personality,
        fleet=args.fleet,
        clock=args.clock,
        speedup=args.speedup,
        mavlink_host=args.mavlink_host,
        mavlink_port_base=args.mavlink_port_base,
        mavlink_out=args.mavlink_out,
        zenoh_connect=tuple(args.zenoh_connect),
        spawn_enu_m=_per_vehicle(args, "spawn", k, (0.0, 0.0, 0.0)),
        yaw_enu_rad=_per_vehicle(args, "yaw", k, 0.0),
        origin=args.origin or DEFAULT_ORIGIN,
        tlog=_per_vehicle(args, "tlog", k, None),
        loop_hz=args.loop_hz,
        physics_hz=args.physics_hz,
        clock_timeout_s=args.clock_timeout,
        parent_pid=args.parent_pid,
        geofence=None if box is None else Geofence(box[:3], box[3:]),
        cpu=args.cpu,
        signing_key=args.signing_key.secret if args.signing_key else None,
        link_up=args.link_up or PERFECT_LINK,
        link_down=args.link_down or PERFECT_LINK,
        link_seed=args.link_seed,
        serial=args.serial,
        param_file=Path(args.param_file.format(sysid=args.instance + k + 1))
        if args.param_file
        else None,
        wipe_params=args.wipe,
    )


def _process_name(args: argparse.Namespace) -> str:
    """Return the log name of the process: drone3, or drones3-22 for several vehicles."""
    first, last = args.instance + 1, args.instance + args.vehicles_per_process
    return f"drone{first}" if first == last else f"drones{first}-{last}"


def main(argv: list[str] | None = None) -> int:
    """Run one drone until SIGINT or SIGTERM."""
    args = build_parser().parse_args(argv)
    logging.basicConfig(
        level=args.log_level.upper(),
        stream=sys.stderr,
        format=f"%(asctime)s %(levelname)s {_process_name(args)} %(name)s: %(message)s",
    )
    log = logging.getLogger("trisar_fleet")
    try:
        configs = configs_from_args(args)
    except (ValueError, TrisarError) as exc:
        log.error("bad options: %s", exc)
        return EXIT_USAGE
    from trisar_fleet.drone import (
        DroneProcess,
        batch_schedule_other_threads,
        pin_process,
        write_line,
    )

    stop = threading.Event()
    for sig in (signal.SIGINT, signal.SIGTERM):
        signal.signal(sig, lambda *_: stop.set())
    try:
        pin_process(args.cpu)  # before the Zenoh session starts its threads
    except OSError as exc:
        log.error("cannot pin drone %d to cpu %s: %s", args.instance + 1, args.cpu, exc)
        return EXIT_FAILED
    try:
        drone = DroneProcess(configs)
    except TrisarError as exc:
        log.error("drone %d would not start: %s", args.instance + 1, exc)
        return EXIT_FAILED
    batch_schedule_other_threads()  # Zenoh's, now that its session is open
    try:
        drone.run(stop, announce=write_line)
    except TrisarError as exc:
        log.error("%s", exc)
        return EXIT_FAILED
    finally:
        drone.close()
    return EXIT_OK


if __name__ == "__main__":
    sys.exit(main())
