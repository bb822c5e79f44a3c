"""MAVSDK 4.x (in-process) flies a real drone process of each personality, directly; and the
second vehicle of a process that runs two (--vehicles-per-process), which it cannot tell apart."""

from __future__ import annotations

import asyncio

import pytest

from tests.integration.mavsdk_flight import NORTH_LEG_M, NORTH_SPEED_M_S, TAKEOFF_ALT_M, fly
from trisar_fleet.contract.personality import Personality

pytestmark = [pytest.mark.integration, pytest.mark.timeout(120)]
SPEEDUP = 2.0


@pytest.mark.parametrize(
    ("personality", "per_process"),
    [(Personality.ARDUCOPTER, 1), (Personality.PX4, 1), (Personality.PX4, 2)],
)
def test_mavsdk_flies_guided_and_offboard_velocity(
    fleet, personality: Personality, per_process: int
) -> None:
    launcher = fleet(
        count=per_process,
        personality=personality,
        speedup=SPEEDUP,
        vehicles_per_process=per_process,
    )
    drone = launcher.drones[-1]  # with two per process: the second, its mate idle beside it
    url = f"udpin://{drone.gcs_host}:{drone.gcs_port}"
    result = asyncio.run(fly(url, personality is Personality.PX4, SPEEDUP))
    assert result.system_id == per_process and len(launcher.procs) == 1
    assert result.autopilot == ("PX4" if personality is Personality.PX4 else "ARDUPILOT")
    assert result.takeoff_alt_m == pytest.approx(TAKEOFF_ALT_M, abs=1.5)
    assert result.cruise_north_m_s == pytest.approx(NORTH_SPEED_M_S, abs=0.5)
    assert result.north_moved_m >= NORTH_LEG_M and result.max_east_drift_m < 1.0
    assert result.max_alt_error_m < 1.0
    assert result.landed and result.disarmed
    if personality is Personality.PX4:
        assert result.mis_takeoff_alt == pytest.approx(TAKEOFF_ALT_M)
    assert all(launcher.alive())
