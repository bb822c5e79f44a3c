"""DroneKit (dronekit2) flies a real ArduCopter-personality drone the way its docs show.

connect(wait_ready=True) -> is_armable -> GUIDED, arm, simple_takeoff -> simple_goto with a
groundspeed -> commands.upload of the sample square, flown in AUTO to its end -> RTL, landed.
Speeds and altitudes are sim-time figures (independent of the speed-up); waits are generous.
"""

from __future__ import annotations

import pytest

from tests.integration.plan_helpers import (
    METROPOLIS_ORIGIN,
    MISSION_FILES,
    horizontal_m,
    latlon,
    until,
)
from trisar_gcs.plans import load_plan

dronekit = pytest.importorskip("dronekit")
pytestmark = [pytest.mark.integration, pytest.mark.timeout(240)]
# DroneKit heartbeats once a wall second: at 4x that is 4 s of sim time against FS_GCS_TIMEOUT's
# 5 s, and a heartbeat a quarter of a second late on a loaded machine sent the drone home (the
# GCS failsafe, as ArduPilot SITL at --speedup 4 would). At 2x a late one has 1.5 s.
SPEEDUP = 2.0
ALT_M = 10.0
GOTO_SPEED_M_S = 5.0


def test_dronekit_guided_goto_and_auto_mission(fleet) -> None:
    drone = fleet(count=1, speedup=SPEEDUP, origin=METROPOLIS_ORIGIN).drones[0]
    vehicle = dronekit.connect(
        f"udpin:{drone.gcs_host}:{drone.gcs_port}", wait_ready=True, timeout=60
    )
    try:
        until("is_armable", lambda: vehicle.is_armable, 60.0)
        assert vehicle.ekf_ok
        vehicle.mode = dronekit.VehicleMode("GUIDED")
        until("GUIDED", lambda: vehicle.mode.name == "GUIDED", 10.0)
        vehicle.armed = True
        until("armed", lambda: vehicle.armed, 10.0)
        vehicle.simple_takeoff(ALT_M)
        here = vehicle.location.global_relative_frame
        until("take-off altitude", lambda: here_alt(vehicle) >= ALT_M - 0.5, 60.0)

        lat, lon = latlon(0.0, 40.0)
        vehicle.simple_goto(dronekit.LocationGlobalRelative(lat, lon, ALT_M), groundspeed=5.0)
        speeds: list[float] = []

        def arrived() -> bool:
            speeds.append(vehicle.groundspeed or 0.0)
            pos = vehicle.location.global_relative_frame
            return horizontal_m(lat, lon, pos.lat, pos.lon) < 1.0 and abs(pos.alt - ALT_M) < 1.0

        until("simple_goto arrival within 1 m", arrived, 90.0)
        assert 0.6 * GOTO_SPEED_M_S < max(speeds) <= 1.15 * GOTO_SPEED_M_S
        assert horizontal_m(here.lat, here.lon, lat, lon) > 35.0

        mission = load_plan(MISSION_FILES / "square.waypoints").mission
        cmds = vehicle.commands
        cmds.download()
        cmds.wait_ready()
        cmds.clear()
        for item in mission:
            cmds.add(
                dronekit.Command(
                    0,
                    0,
                    0,
                    item.frame,
                    item.command,
                    0,
                    int(item.autocontinue),
                    item.param1,
                    item.param2,
                    item.param3,
                    item.param4,
                    item.x,
                    item.y,
                    item.z,
                )
            )
        cmds.upload(timeout=30.0)
        cmds.download()
        cmds.wait_ready()
        assert cmds.count == len(mission)
        assert [c.command for c in cmds] == [i.command for i in mission]

        vehicle.mode = dronekit.VehicleMode("AUTO")
        until("AUTO", lambda: vehicle.mode.name == "AUTO", 10.0)
        last = mission[-1]
        corners = [i for i in mission if i.command == 16]

        def at_end() -> bool:
            pos = vehicle.location.global_relative_frame
            return (
                cmds.next == len(mission) and horizontal_m(last.x, last.y, pos.lat, pos.lon) < 2.0
            )

        visited = set()

        def flying_square() -> bool:
            pos = vehicle.location.global_relative_frame
            for k, c in enumerate(corners):
                if horizontal_m(c.x, c.y, pos.lat, pos.lon) < 2.0:
                    visited.add(k)
            return at_end() and len(visited) == len(corners)

        until("every corner and the mission's end", flying_square, 120.0, step_s=0.02)

        vehicle.mode = dronekit.VehicleMode("RTL")
        until("RTL landed and disarmed", lambda: not vehicle.armed, 120.0)
        pos = vehicle.location.global_relative_frame
        home_lat, home_lon = latlon(0.0, 0.0)
        assert horizontal_m(home_lat, home_lon, pos.lat, pos.lon) < 2.0
        assert pos.alt < 0.5
    finally:
        vehicle.close()


def here_alt(vehicle) -> float:  # type: ignore[no-untyped-def]
    return vehicle.location.global_relative_frame.alt or 0.0
