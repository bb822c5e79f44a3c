"""The study's JSBSim backend: one long-lived drone fleet per worker, reset between episodes.

A worker starts its `FleetStack` (drone processes, Zenoh router session, MAVLink links) at its
first episode and keeps it; before every episode it resets the fleet through sim/reset (vehicles
back on the ground below their ring position, sim time zero, batteries full); the episode's
bring-to-start phase takes them up. A reset fleet flies a seed bit for bit like a fresh one
(tests/integration/test_fleet_reset_determinism.py); the runner still gives each worker a fixed
job order, so nothing about a study depends on scheduling. A fleet that failed an episode, or
lost a vehicle in one, is discarded; the next episode starts a fresh fleet.

Chaos (chaos.py) strikes this fleet through `strike`: it kills or stops one drone process or
cuts one vehicle's ground link. A stopped drone is continued before the fleet is discarded or
closed, so it stops like the others and no process is left behind.
"""

from __future__ import annotations

import contextlib
import logging
import os
import signal
from collections.abc import Iterator
from pathlib import Path

from trisar_gcs.episode.fleet import Fleet
from trisar_gcs.errors import GcsError
from trisar_gcs.experiments.chaos import Fault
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
        self._stopped: list[int] = []  # drone pids a chaos hang stopped

    @contextlib.contextmanager
    def episode_fleet(self) -> Iterator[Fleet]:
        """Start the stack if needed, reset it, and yield the episode's fleet seam."""
        if self._stack is None:
            self._stack = FleetStack(self._config).start()
            logger.info("fleet up in %.1f s", self._stack.startup_wall_s)
        self._episodes += 1
        self._stack.reset(f"episode-{self._episodes}")
        yield self._stack.episode_fleet(self._agent_ids)

    def strike(self, fault: Fault) -> None:
        """Deliver a chaos fleet fault to vehicle `fault.vehicle` of the running fleet now."""
        stack = self._stack
        if stack is None or stack.launcher is None or fault.vehicle is None:
            raise GcsError(f"chaos {fault.describe()}: no launched fleet to strike")
        sysid = fault.vehicle + 1
        if fault.kind == "link-cut":
            stack.links[fault.vehicle].sever()
        else:
            pid = next(d.pid for d in stack.launcher.drones if d.sysid == sysid)
            if fault.kind == "drone-hang":
                self._stopped.append(pid)
            os.kill(pid, signal.SIGKILL if fault.kind == "drone-kill" else signal.SIGSTOP)
        logger.warning("chaos: %s (system id %d)", fault.describe(), sysid)

    def _continue_stopped(self) -> None:
        """SIGCONT the drones a chaos hang stopped, so they can stop with the fleet."""
        for pid in self._stopped:
            with contextlib.suppress(ProcessLookupError):
                os.kill(pid, signal.SIGCONT)
        self._stopped = []

    def discard(self) -> None:
        """Stop this fleet; the next episode starts a fresh one (same ports and name)."""
        if self._stack is not None:
            logger.warning(
                "fleet %s discarded after %d episodes", self._config.fleet, self._episodes
            )
        self.close()

    def close(self) -> None:
        """Stop the drone processes and the ground side."""
        self._continue_stopped()
        if self._stack is not None:
            self._stack.close()
            self._stack = None
