"""`trisar bridge` puts a MAVLink vehicle with no Zenoh of its own on the fleet bus."""

from __future__ import annotations

import math
import os
import signal
import subprocess

import pytest

from tests.integration.mission_helpers import TRISAR
from trisar_fleet.contract.frames import GeodeticOrigin
from trisar_fleet.contract.launcher import FleetLauncher, FleetSpec
from trisar_fleet.contract.zenoh_config import ZenohMode, ZenohSettings
from trisar_gcs.links.bus import Bus, FleetView

pytestmark = [pytest.mark.integration, pytest.mark.timeout(120)]

ORIGIN = GeodeticOrigin(47.397742, 8.545594, 488.0)  # PX4 SITL's Zurich field
SPAWN = (5.0, -3.0, 0.0)


def test_bridge_publishes_state_and_liveliness(
    zenoh_router: str, fleet_name: str, free_udp_port: int
) -> None:
    spec = FleetSpec(
        count=1, fleet=fleet_name, mavlink_port_base=free_udp_port, spawns=(SPAWN,), origin=ORIGIN
    )  # no Zenoh: the bridge speaks for it
    launcher = FleetLauncher(spec)
    launcher.start()
    port = free_udp_port
    bridge = subprocess.Popen(
        [
            *TRISAR,
            "bridge",
            f"--mavlink=udpin:127.0.0.1:{port}",
            "--fleet",
            fleet_name,
            "--zenoh-connect",
            zenoh_router,
            f"--origin={ORIGIN.lat_deg},{ORIGIN.lon_deg},{ORIGIN.alt_m}",
        ],
        stdout=subprocess.PIPE,
        text=True,
        start_new_session=True,
    )
    try:
        with Bus(ZenohSettings(mode=ZenohMode.CLIENT, connect=(zenoh_router,))) as bus:
            view = FleetView(bus, fleet_name)
            assert bridge.stdout is not None
            assert "bridging vehicle 1 (arducopter)" in bridge.stdout.readline()
            assert view.wait_until(lambda latest, _: 1 in latest and 1 in view.alive_ids(), 20.0)
            state = view.latest()[1]
            assert math.dist(state.pos_enu_m, SPAWN) < 0.5
            assert state.landed and not state.armed and state.mode == "manual"
            assert 99.0 <= state.battery_pct <= 100.0
            launcher.stop()  # the vehicle goes silent: the bridge drops its token
            assert view.wait_until(lambda _, lost: 1 in lost, 10.0)
            view.close()
    finally:
        launcher.stop()
        os.killpg(bridge.pid, signal.SIGTERM)
        assert bridge.wait(timeout=10) == 0
        bridge.stdout.close()  # type: ignore[union-attr]
