"""Reboot and the parameter file against real drone processes, with pymavlink.

One ArduCopter drone with a --param-file: the banner on PARAM_REQUEST_LIST, a PARAM_SET written
to the file, reboots refused while armed (and with an unsupported param 1), then a reboot that
goes silent, comes back with time_boot_ms restarted, disarmed, settling again, banner sent and
the parameter and the mission kept; a forced reboot while armed. Then the process is restarted
on the same file (the value is kept) and with --wipe (the default is back).
"""

from __future__ import annotations

from pathlib import Path

import pytest
from pymavlink.dialects.v20 import ardupilotmega as mavlink2

from tests.integration.mission_client import download, fields, upload, waypoint
from tests.integration.pymavlink_gcs import PymavlinkGcs
from trisar_fleet.contract.frames import DEFAULT_ORIGIN
from trisar_fleet.mavlink.reboot import REBOOT_FORCE_MAGIC, REBOOT_SILENT_S

pytestmark = [pytest.mark.integration, pytest.mark.timeout(120)]
SPEEDUP = 4.0
REBOOT = mavlink2.MAV_CMD_PREFLIGHT_REBOOT_SHUTDOWN


def _param(gcs: PymavlinkGcs, name: str) -> float:
    k = len(gcs.seen)
    gcs.mav.param_request_read_send(1, 1, name.encode(), -1)
    return gcs.wait_msg("PARAM_VALUE", lambda m: m.param_id == name, 5.0, since=k).param_value


def _texts(gcs: PymavlinkGcs, since: int) -> list[str]:
    return [m.text for m in gcs.seen[since:] if m.get_type() == "STATUSTEXT"]


def _ready(gcs: PymavlinkGcs) -> bool:
    health = gcs.last["SYS_STATUS"].onboard_control_sensors_health
    return bool(health & mavlink2.MAV_SYS_STATUS_PREARM_CHECK)


def _arm(gcs: PymavlinkGcs) -> None:
    gcs.wait("ready to arm", lambda: "SYS_STATUS" in gcs.last and _ready(gcs), 20.0)
    assert gcs.command(400, 1).result == mavlink2.MAV_RESULT_ACCEPTED
    gcs.wait("armed", gcs.armed, 5.0)


def _up_long_enough(gcs: PymavlinkGcs) -> None:
    up_ms = (REBOOT_SILENT_S + 1.5) * 1000
    gcs.wait("up long enough", lambda: gcs.last["ATTITUDE"].time_boot_ms > up_ms, 10.0)


def _rebooted(gcs: PymavlinkGcs, since: int) -> int:
    """Wait for the vehicle to come back; return the index of its first frame after the gap.

    The reboot was sent more than REBOOT_SILENT_S + 1.5 s after boot (`_up_long_enough`), so the
    new boot's frames are the first whose time_boot_ms goes back.
    """
    before = gcs.last["ATTITUDE"].time_boot_ms
    gcs.wait_msg("ATTITUDE", lambda m: m.time_boot_ms < before, 10.0, since=since)
    return next(
        i
        for i, m in enumerate(gcs.seen[since:], since)
        if hasattr(m, "time_boot_ms") and m.time_boot_ms < before
    )


def test_reboot_keeps_parameters_across_reboots_and_restarts(fleet, tmp_path: Path) -> None:
    template = str(tmp_path / "vehicle{sysid}.parm")
    path = tmp_path / "vehicle1.parm"
    launcher = fleet(count=1, speedup=SPEEDUP, param_file=template)
    drone = launcher.drones[0]
    gcs = PymavlinkGcs(drone.gcs_host, drone.gcs_port)
    try:
        gcs.connect()
        assert "RTL_ALT 15" in path.read_text().splitlines()  # the table, from the first run
        k = len(gcs.seen)
        gcs.mav.param_request_list_send(1, 1)
        gcs.wait_msg("STATUSTEXT", lambda m: m.text == "Frame: QUAD/X", 5.0, since=k)
        assert _texts(gcs, k)[0].startswith("ArduCopter V4.5.7 (")
        gcs.mav.param_set_send(1, 1, b"RTL_ALT", 42.0, mavlink2.MAV_PARAM_TYPE_REAL32)
        gcs.wait_msg("PARAM_VALUE", lambda m: m.param_id == "RTL_ALT" and m.param_value == 42, 5.0)
        assert "RTL_ALT 42" in path.read_text().splitlines()

        _arm(gcs)
        for p1 in (1, 2):  # armed: FAILED, whatever param 1 says (ArduPilot checks that first)
            k = len(gcs.seen)
            assert gcs.command(REBOOT, p1).result == mavlink2.MAV_RESULT_FAILED
            gcs.wait_msg("STATUSTEXT", lambda m: "disarm first" in m.text, 5.0, since=k)
        gcs.pump(0.5)
        assert gcs.armed()
        assert gcs.command(400, 0, 21196).result == mavlink2.MAV_RESULT_ACCEPTED
        gcs.wait("disarmed", lambda: not gcs.armed(), 5.0)
        assert gcs.command(REBOOT, 2).result == mavlink2.MAV_RESULT_UNSUPPORTED  # shutdown

        lat, lon = DEFAULT_ORIGIN.lat_deg, DEFAULT_ORIGIN.lon_deg
        plan = [waypoint(lat, lon, 0.0), waypoint(lat + 1e-4, lon, 10.0), waypoint(lat, lon, 12.0)]
        assert upload(gcs, plan).type == mavlink2.MAV_MISSION_ACCEPTED
        stored = fields(download(gcs))[1:]  # seq 0 is home, set again at boot

        _up_long_enough(gcs)
        k = len(gcs.seen)
        assert gcs.command(REBOOT, 1).result == mavlink2.MAV_RESULT_ACCEPTED
        first = _rebooted(gcs, k)
        # Silent for the boot: the first frame after it is stamped at least that far in.
        assert REBOOT_SILENT_S == 3.0  # a flight controller's boot, not an instant restart
        assert 2999 <= gcs.seen[first].time_boot_ms < 4500
        gcs.wait_msg("SYS_STATUS", lambda m: True, 5.0, since=first)
        assert not _ready(gcs)  # its sensors settle again after boot
        gcs.wait_msg("STATUSTEXT", lambda m: m.text == "Frame: QUAD/X", 5.0, since=k)  # banner
        assert not gcs.armed() and gcs.mode() == "STABILIZE"
        assert _param(gcs, "RTL_ALT") == 42.0
        assert fields(download(gcs))[1:] == stored  # the mission is kept too, as in storage

        _arm(gcs)  # forced reboot while armed: accepted, comes back disarmed
        _up_long_enough(gcs)
        k = len(gcs.seen)
        ack = gcs.command(REBOOT, 1, 0, 0, 0, 0, REBOOT_FORCE_MAGIC)
        assert ack.result == mavlink2.MAV_RESULT_ACCEPTED
        first = _rebooted(gcs, k)
        # Nothing between the ACK and the boot's banner: not even the forced disarm's STATUSTEXT.
        after = gcs.seen.index(ack) + 1
        boot = next(
            i
            for i, m in enumerate(gcs.seen[after:], after)
            if m.get_type() == "STATUSTEXT" and m.text.startswith("ArduCopter V")
        )
        assert boot <= first
        between = gcs.seen[after:boot]
        assert between == [], [(m.get_type(), getattr(m, "text", "")) for m in between]
        gcs.wait_msg("HEARTBEAT", lambda m: m.get_srcSystem() == 1, 5.0, since=first)
        assert not gcs.armed()
    finally:
        gcs.close()
    launcher.stop()

    for wipe, expected in ((False, 42.0), (True, 15.0)):  # a process restart on the same file
        again = fleet(count=1, speedup=SPEEDUP, param_file=template, wipe_params=wipe)
        gcs = PymavlinkGcs(again.drones[0].gcs_host, again.drones[0].gcs_port)
        try:
            gcs.connect()
            assert _param(gcs, "RTL_ALT") == expected
        finally:
            gcs.close()
        again.stop()
    assert "RTL_ALT 15" in path.read_text().splitlines()
