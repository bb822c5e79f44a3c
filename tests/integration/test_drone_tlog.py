"""A drone's --tlog recording is what pymavlink's mavlogdump.py reads."""

from __future__ import annotations

import subprocess
from pathlib import Path

import pytest
from pymavlink import mavutil

from tests.integration.console_scripts import console_script
from tests.integration.pymavlink_gcs import PymavlinkGcs

pytestmark = [pytest.mark.integration, pytest.mark.timeout(60)]


def test_tlog_is_read_by_mavlogdump(fleet, tmp_path: Path) -> None:
    launcher = fleet(count=1, speedup=2.0, tlog_dir=tmp_path)
    drone = launcher.drones[0]
    gcs = PymavlinkGcs(drone.gcs_host, drone.gcs_port)
    try:
        gcs.connect()
        gcs.command(31000)  # something of ours in the log: a command and its ACK
    finally:
        gcs.close()
    launcher.stop()
    path = tmp_path / "vehicle1.tlog"
    log = mavutil.mavlink_connection(str(path), dialect="ardupilotmega")
    types: dict[str, int] = {}
    try:
        while (msg := log.recv_match()) is not None:
            types[msg.get_type()] = types.get(msg.get_type(), 0) + 1
    finally:
        log.close()
    assert types.get("HEARTBEAT", 0) >= 1 and types.get("COMMAND_ACK") == 1
    assert types.get("COMMAND_LONG") == 1  # received frames are recorded too
    exe = console_script("mavlogdump.py")
    out = subprocess.run(
        [exe, "--types", "COMMAND_ACK", str(path)],
        capture_output=True,
        text=True,
        timeout=30,
        check=True,
    ).stdout
    assert "COMMAND_ACK" in out and "31000" in out
