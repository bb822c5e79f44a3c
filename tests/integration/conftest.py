"""Fixtures for tests with real drone processes: a Zenoh router and a `fleet` factory.

`fleet(count=..., personality=...)` starts drones through the public launcher on a free block of
UDP ports with this test's unique fleet name, waits for every readiness line, and stops every
process group in `finally` (terminate, wait, kill).
"""

from __future__ import annotations

import socket
from collections.abc import Callable, Iterator
from typing import Any

import pytest

from tests.conftest import find_free_port_block
from trisar_fleet.contract.launcher import FleetLauncher, FleetSpec
from trisar_fleet.contract.personality import Personality
from trisar_fleet.contract.ports import port_stride
from trisar_fleet.contract.zenoh_config import ZenohMode, ZenohSettings


@pytest.fixture
def zenoh_router(zenoh_endpoint: str) -> Iterator[str]:
    """A router-mode Zenoh session listening on a free tcp port; yields its endpoint."""
    from trisar_fleet.bus import open_session

    session = open_session(ZenohSettings(mode=ZenohMode.ROUTER, listen=(zenoh_endpoint,)))
    try:
        yield zenoh_endpoint
    finally:
        session.close()


FleetFactory = Callable[..., FleetLauncher]


@pytest.fixture
def fleet(fleet_name: str, zenoh_router: str) -> Iterator[FleetFactory]:
    """Factory: start N drones (kwargs go to FleetSpec); every one is stopped at teardown."""
    launchers: list[FleetLauncher] = []

    def start(
        count: int = 1, personality: Personality = Personality.ARDUCOPTER, **kwargs: Any
    ) -> FleetLauncher:
        base = find_free_port_block(count, port_stride(personality), socket.SOCK_DGRAM)
        spec = FleetSpec(
            count=count,
            personality=personality,
            fleet=fleet_name,
            mavlink_port_base=base,
            zenoh_connect=(zenoh_router,),
            **kwargs,
        )
        launcher = FleetLauncher(spec, ready_timeout_s=30.0)
        launchers.append(launcher)
        launcher.start()
        return launcher

    try:
        yield start
    finally:
        for launcher in launchers:
            launcher.stop()
