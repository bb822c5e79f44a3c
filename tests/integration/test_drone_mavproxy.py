"""MAVProxy (headless) routes between a real drone and MAVSDK: the same flight works through it."""

from __future__ import annotations

import asyncio
import contextlib
import os
import signal
import socket
import subprocess
from pathlib import Path

import pytest

from tests.conftest import find_free_port
from tests.integration.console_scripts import console_script
from tests.integration.mavsdk_flight import NORTH_LEG_M, NORTH_SPEED_M_S, fly

pytestmark = [pytest.mark.integration, pytest.mark.timeout(150)]
SPEEDUP = 2.0


def test_mavsdk_flight_through_mavproxy(fleet, tmp_path: Path) -> None:
    exe = console_script("mavproxy.py")  # README install: pip install --no-deps MAVProxy
    drone = fleet(count=1, speedup=SPEEDUP).drones[0]
    out_port = find_free_port(socket.SOCK_DGRAM)
    proxy = subprocess.Popen(
        [
            exe,
            f"--master=udpin:{drone.gcs_host}:{drone.gcs_port}",
            f"--out=udp:127.0.0.1:{out_port}",
            "--daemon",
            "--non-interactive",
            f"--state-basedir={tmp_path}",
            "--logfile",
            str(tmp_path / "proxy.tlog"),
        ],
        stdin=subprocess.DEVNULL,
        stdout=subprocess.DEVNULL,
        stderr=subprocess.DEVNULL,
        start_new_session=True,
        cwd=tmp_path,
    )
    try:
        result = asyncio.run(fly(f"udpin://127.0.0.1:{out_port}", False, SPEEDUP))
        assert proxy.poll() is None, "MAVProxy died"
    finally:
        os.killpg(proxy.pid, signal.SIGTERM)
        try:
            proxy.wait(timeout=5)
        except subprocess.TimeoutExpired:
            proxy.kill()
            proxy.wait(timeout=5)
        with contextlib.suppress(ProcessLookupError):
            os.killpg(proxy.pid, signal.SIGKILL)  # any helper MAVProxy left in its group
    assert result.system_id == 1 and result.autopilot == "ARDUPILOT"
    assert result.cruise_north_m_s == pytest.approx(NORTH_SPEED_M_S, abs=0.5)
    assert result.north_moved_m >= NORTH_LEG_M and result.max_east_drift_m < 1.0
    assert result.landed and result.disarmed
