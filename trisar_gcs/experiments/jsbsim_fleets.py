"""The study's JSBSim backend: one long-lived drone fleet per worker, reset between episodes.

A worker starts its `FleetStack` (drone processes, Zenoh router session, MAVLink links) at its
first episode and keeps it; before every episode it resets the fleet through sim/reset (vehicles
back on the ground below their ring position, sim time zero, batteries full); the episode's
bring-to-start phase takes them up. A reset fleet flies a seed bit for bit like a fresh one
(tests/integration/test_fleet_reset_determinism.py); the runner still gives each worker a fixed
job order, so nothing about a study depends on scheduling. A fleet that failed an episode, or
lost a vehicle in one, is discarded; the next episode starts a fresh fleet.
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


class JsbsimFleets:
    """A lazily started FleetStack handing out one reset MavlinkFleet per episode."""

    def __init__(
        self,
        scenario: Scenario,
        fleet_name: str,
        port_base: int,
        log_dir: Path | None = None,
        *,
        cpu_offset: int = 0,
    ) -> None:
        self._agent_ids = tuple(a.agent_id for a in scenario.agents)
        self._config = StackConfig.for_scenario(
            scenario, fleet_name, mavlink_port_base=port_base, cpu_offset=cpu_offset
        )
        self._stack: FleetStack | None = None
        self._episodes = 0
        self._log_dir = log_dir

    @contextlib.contextmanager
    def episode_fleet(self) -> Iterator[Fleet]:
        """Start the stack if needed, reset it, and yield the episode's fleet seam."""
        if self._stack is None:
            self._stack = FleetStack(self._config).start()
            logger.info("fleet up in %.1f s", self._stack.startup_wall_s)
        self._episodes += 1
        self._stack.reset(f"episode-{self._episodes}")
        yield self._stack.episode_fleet(self._agent_ids)

    def discard(self) -> None:
        """Stop this fleet; the next episode starts a fresh one (same ports and name)."""
        if self._stack is not None:
            logger.warning(
                "fleet %s discarded after %d episodes", self._config.fleet, self._episodes
            )
            self._stack.close()
            self._stack = None

    def close(self) -> None:
        """Stop the drone processes and the ground side."""
        if self._stack is not None:
            self._stack.close()
            self._stack = None
