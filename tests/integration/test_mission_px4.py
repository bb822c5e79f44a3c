"""The same ground station flies PX4-like vehicles: arm, MIS_TAKEOFF_ALT + NAV_TAKEOFF, setpoints
streamed before OFFBOARD, then the mission, all read off the heartbeat's autopilot id."""

from __future__ import annotations

from pathlib import Path

import pytest
from pymavlink import mavutil

from tests.integration.mission_helpers import run_trisar
from trisar_gcs.episode.record import read_record

pytestmark = [pytest.mark.integration, pytest.mark.timeout(180)]

PX4_OFFBOARD_MAIN_MODE = 6


def test_px4_personality_flies_the_mission(tmp_path: Path) -> None:
    out = tmp_path / "px4"
    done = run_trisar(
        [
            "run",
            "--backend",
            "jsbsim",
            "--personality",
            "px4",
            "--seed",
            "2",
            "--out",
            str(out),
            "--no-plot",
        ]
    )
    assert done.returncode == 0, done.stderr[-2000:]
    rec = read_record(out)
    assert rec["completed"] is True
    assert rec["backend_info"]["personality"] == "px4"
    log = mavutil.mavlink_connection(str(out / "tlogs" / "vehicle1.tlog"))
    autopilots, offboard_at, first_setpoint_at, takeoff_alt = set(), None, None, None
    n = 0
    while (msg := log.recv_match()) is not None:
        n += 1
        kind = msg.get_type()
        if kind == "HEARTBEAT" and msg.get_srcSystem() == 1:
            autopilots.add(msg.autopilot)
        elif kind == "PARAM_SET":
            takeoff_alt = (msg.param_id, msg.param_value)
        elif kind == "SET_POSITION_TARGET_LOCAL_NED" and first_setpoint_at is None:
            first_setpoint_at = n
        elif (
            kind == "COMMAND_LONG"
            and msg.command == 176
            and msg.param2 == PX4_OFFBOARD_MAIN_MODE
            and offboard_at is None
        ):
            offboard_at = n
    log.close()
    assert autopilots == {mavutil.mavlink.MAV_AUTOPILOT_PX4}
    assert takeoff_alt == ("MIS_TAKEOFF_ALT", pytest.approx(10.0, abs=0.01))
    assert first_setpoint_at is not None and offboard_at is not None
    assert first_setpoint_at < offboard_at, "setpoints must stream before OFFBOARD"
