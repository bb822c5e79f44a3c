"""The ground link's scripted goto and mission calls fly a real drone.

Take off, goto 40 m north at 5 m/s, then the sample square in AUTO.MISSION: every corner's
MISSION_ITEM_REACHED, and the mission's end. PX4 personality (DO_REPOSITION, no home item); the
ArduCopter path (guided goto, home at seq 0, AUTO) is what the DroneKit and MAVProxy tests fly,
and `benchmarks.mission` flies both through these calls.
"""

from __future__ import annotations

import pytest

from tests.integration.plan_helpers import METROPOLIS_ORIGIN, MISSION_FILES, latlon
from trisar_fleet.contract.personality import Personality
from trisar_gcs.links.mavlink_link import MavlinkLink
from trisar_gcs.links.navigator import Navigator
from trisar_gcs.plans import MissionType, load_plan

pytestmark = [pytest.mark.integration, pytest.mark.timeout(200)]
SPEEDUP = 4.0
ALT_M = 10.0


def test_goto_then_square_mission(fleet) -> None:
    personality = Personality.PX4
    drone = fleet(
        count=1, personality=personality, speedup=SPEEDUP, origin=METROPOLIS_ORIGIN
    ).drones[0]
    plan = load_plan(MISSION_FILES / "square.plan")
    with MavlinkLink(f"udpin:{drone.gcs_host}:{drone.gcs_port}") as link, Navigator(link) as nav:
        link.wait_heartbeat(15.0)
        assert nav.upload(plan, (MissionType.MISSION,)) >= len(plan.mission)
        nav.arm_and_takeoff(ALT_M, timeout_s=60.0)
        lat, lon = latlon(0.0, 40.0)
        nav.goto(lat, lon, ALT_M, speed_m_s=5.0)
        assert nav.wait_arrival(lat, lon, ALT_M, radius_m=1.0, timeout_s=60.0) <= 1.0

        nav.start_mission()
        first = 1 if nav.home_at_seq0 else 0
        corners = [first + k for k, i in enumerate(plan.mission) if i.command == 16]
        last = first + len(plan.mission) - 1
        nav.wait_mission_end(last, timeout_s=90.0)
        assert set(corners) <= set(nav.reached)
        assert nav.reached == sorted(nav.reached)
