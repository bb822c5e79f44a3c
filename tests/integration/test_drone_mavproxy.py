"""MAVProxy (headless) routes between a real drone and MAVSDK: the same flight works through it."""

from __future__ import annotations

import asyncio
import socket
from pathlib import Path

import pytest

from tests.conftest import find_free_port
from tests.integration.mavproxy import mavproxy_daemon
from tests.integration.mavsdk_flight import NORTH_LEG_M, NORTH_SPEED_M_S, fly

pytestmark = [pytest.mark.integration, pytest.mark.timeout(150)]
SPEEDUP = 2.0


def test_mavsdk_flight_through_mavproxy(fleet, tmp_path: Path) -> None:
    drone = fleet(count=1, speedup=SPEEDUP).drones[0]
    out_port = find_free_port(socket.SOCK_DGRAM)
    master = f"udpin:{drone.gcs_host}:{drone.gcs_port}"
    with mavproxy_daemon(master, out_port, tmp_path):
        result = asyncio.run(fly(f"udpin://127.0.0.1:{out_port}", False, SPEEDUP))
    assert result.system_id == 1 and result.autopilot == "ARDUPILOT"
    assert result.cruise_north_m_s == pytest.approx(NORTH_SPEED_M_S, abs=0.5)
    assert result.north_moved_m >= NORTH_LEG_M and result.max_east_drift_m < 1.0
    assert result.landed and result.disarmed
