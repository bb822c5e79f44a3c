"""The `mavlink` backend of `trisar gcs`: vehicles already running, given their MAVLink URLs.

`open_fleet` opens a FleetStack over the --mavlink links (vehicle i is scenario agent i, system id
i + 1) and the Zenoh bus (serving a router, or a client of --zenoh-connect), and yields the
episode's MavlinkFleet; leaving the context closes links and session but stops no vehicle.
"""

from __future__ import annotations

import argparse
from collections.abc import Iterator
from contextlib import contextmanager
from typing import TYPE_CHECKING

if TYPE_CHECKING:
    from trisar_gcs.mission.scenario import Scenario
    from trisar_gcs.stack.fleet import MavlinkFleet


@contextmanager
def open_fleet(args: argparse.Namespace, scenario: Scenario) -> Iterator[MavlinkFleet]:
    """Attach to the running vehicles and yield the episode's fleet seam.

    Raises:
        ScenarioError: when the number of --mavlink URLs is not the scenario's agent count.
    """
    from trisar_fleet.contract.zenoh_config import DEFAULT_ZENOH_ENDPOINT
    from trisar_gcs.errors import ScenarioError
    from trisar_gcs.progress import note
    from trisar_gcs.stack.stack import FleetStack, StackConfig

    if len(args.mavlink) != len(scenario.agents):
        raise ScenarioError(
            str(scenario.path),
            "agents",
            f"{len(scenario.agents)} agents but {len(args.mavlink)} --mavlink URLs",
        )
    config = StackConfig(
        fleet=args.fleet,
        spawns_enu_m=(),
        origin=scenario.origin,
        clock=args.clock,
        dt_s=scenario.thresholds.dt_s,
        zenoh_connect=args.zenoh_connect,
        zenoh_listen=None if args.zenoh_connect else (args.zenoh_listen or DEFAULT_ZENOH_ENDPOINT),
        mavlink_urls=tuple(args.mavlink),
        tlog_dir=args.out / "tlogs",
        signing_key=args.signing_key,
    )
    quiet = getattr(args, "quiet", False)
    with FleetStack(config) as stack:
        yield stack.episode_fleet(
            [a.agent_id for a in scenario.agents],
            land_at_finish=not args.no_land,
            on_phase=None if quiet else lambda p: note(f"phase: {p}"),
        )
