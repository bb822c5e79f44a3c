"""The study's JSBSim backend: one long-lived drone fleet per worker, reset between episodes.

A worker starts its `FleetStack` (drone processes, Zenoh router session, MAVLink links) at the
first episode and keeps it; before every episode it resets the fleet through sim/reset (vehicles
back on the ground at their spawn, sim time zero, batteries full), so every episode, the first
included, starts from the same reset state and a seed fixes the episode whichever worker runs it.
Vehicles boot and reset on the ground below their ring position; the episode's bring-to-start
phase takes them up to it.
"""

from __future__ import annotations

import contextlib
import logging
from collections.abc import Iterator
from pathlib import Path

from trisar_gcs.episode.fleet import Fleet
from trisar_gcs.mission.scenario import Scenario
from trisar_gcs.stack.stack import FleetStack, StackConfig

logger = logging.getLogger(__name__)

GROUND_Z_M = 0.0


class JsbsimFleets:
    """A lazily started FleetStack handing out one reset MavlinkFleet per episode."""

    def __init__(self, scenario: Scenario, fleet_name: str, port_base: int,
                 log_dir: Path | None = None) -> None:
        ground = tuple((a.spawn_enu_m[0], a.spawn_enu_m[1], GROUND_Z_M) for a in scenario.agents)
        self._agent_ids = tuple(a.agent_id for a in scenario.agents)
        self._stack = FleetStack(StackConfig(
            fleet=fleet_name, spawns_enu_m=ground, origin=scenario.origin,
            dt_s=scenario.thresholds.dt_s, mavlink_port_base=port_base))
        self._started = False
        self._episodes = 0
        self._log_dir = log_dir

    @contextlib.contextmanager
    def episode_fleet(self) -> Iterator[Fleet]:
        """Start the stack once, reset it, and yield the episode's fleet seam."""
        if not self._started:
            self._stack.start()
            self._started = True
            logger.info("fleet up in %.1f s", self._stack.startup_wall_s)
        self._episodes += 1
        self._stack.reset(f"episode-{self._episodes}")
        yield self._stack.episode_fleet(self._agent_ids)

    def close(self) -> None:
        """Stop the drone processes and the ground side."""
        self._stack.close()
