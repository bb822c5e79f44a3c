"""MAVSDK 4.x (in-process) flies goto, offboard position, a mission and a geofence, PX4 personality.

The drone runs faster than real time; every wait is bounded polling with generous limits.
"""

from __future__ import annotations

import asyncio
import math
import time
from collections.abc import Awaitable, Callable

import pytest
from mavsdk.asyncio import ComponentType, Configuration, Mavsdk
from mavsdk.asyncio.plugins.action import ActionAsync
from mavsdk.asyncio.plugins.geofence import GeofenceAsync
from mavsdk.asyncio.plugins.mission import MissionAsync
from mavsdk.asyncio.plugins.offboard import OffboardAsync
from mavsdk.asyncio.plugins.telemetry import TelemetryAsync
from mavsdk.plugins.geofence import FenceType, GeofenceData, Point, Polygon
from mavsdk.plugins.mission import MissionItem, MissionPlan
from mavsdk.plugins.offboard import OffboardError, PositionNedYaw
from mavsdk.plugins.telemetry import FlightMode

from trisar_fleet.contract.frames import enu_to_geodetic
from trisar_fleet.contract.personality import Personality
from trisar_fleet.drone import DEFAULT_ORIGIN

pytestmark = [pytest.mark.integration, pytest.mark.timeout(240)]
SPEEDUP = 4.0
NAN = float("nan")


async def until(what: str, check: Callable[[], Awaitable[bool]], timeout_s: float) -> None:
    """Poll check() every 50 ms until true; raise TimeoutError naming `what`."""
    deadline = time.monotonic() + timeout_s
    while not await check():
        if time.monotonic() > deadline:
            raise TimeoutError(f"MAVSDK: {what} not within {timeout_s} s")
        await asyncio.sleep(0.05)


def _geo(east: float, north: float) -> tuple[float, float]:
    lat, lon, _ = enu_to_geodetic((east, north, 0.0), DEFAULT_ORIGIN)
    return lat, lon


def _item(east: float, north: float, alt_m: float) -> MissionItem:
    lat, lon = _geo(east, north)
    return MissionItem(
        lat, lon, alt_m, 8.0, False, NAN, NAN, MissionItem.CameraAction.NONE, NAN, NAN,
        2.0, NAN, NAN, MissionItem.VehicleAction.NONE,
    )  # fmt: skip


class Flight:
    """One MAVSDK connection's plugins and the checks the tests share."""

    def __init__(self, system) -> None:
        self.action = ActionAsync(system)
        self.telemetry = TelemetryAsync(system)
        self.offboard = OffboardAsync(system)
        self.mission = MissionAsync(system)
        self.geofence = GeofenceAsync(system)

    def destroy(self) -> None:
        for plugin in (self.action, self.telemetry, self.offboard, self.mission, self.geofence):
            plugin.destroy()

    async def north_east_down(self) -> tuple[float, float, float]:
        p = (await self.telemetry.position_velocity_ned()).position
        return p.north_m, p.east_m, p.down_m

    async def near(self, ned: tuple[float, float, float], tol_m: float) -> bool:
        return math.dist(await self.north_east_down(), ned) < tol_m

    async def take_off(self, alt_m: float = 10.0) -> None:
        await until("health_all_ok", self.telemetry.health_all_ok, 30.0)
        await self.action.set_takeoff_altitude(alt_m)
        await self.action.arm()
        await self.action.takeoff()

        async def high() -> bool:
            return (await self.telemetry.position()).relative_altitude_m > alt_m - 0.5

        await until("take-off altitude", high, 60.0)

    async def landed_and_disarmed(self) -> None:
        async def down() -> bool:
            return not await self.telemetry.in_air() and not await self.telemetry.armed()

        await until("landed and disarmed", down, 120.0)


async def _connected(url: str, body: Callable[[Flight], Awaitable[None]]) -> None:
    config = Configuration.create_with_component_type(ComponentType.GROUND_STATION)
    async with Mavsdk(config) as sdk:
        await sdk.add_any_connection(url)
        system = await sdk.first_autopilot(timeout_s=15.0)
        assert system is not None
        flight = Flight(system)
        try:
            await body(flight)
        finally:
            flight.destroy()


def _url(fleet) -> str:
    drone = fleet(count=1, personality=Personality.PX4, speedup=SPEEDUP).drones[0]
    return f"udpin://{drone.gcs_host}:{drone.gcs_port}"


async def _goto_offboard_mission(f: Flight) -> None:
    await f.take_off()
    lat, lon = _geo(0.0, 30.0)
    amsl = DEFAULT_ORIGIN.alt_m + 15.0
    await f.action.goto_location(lat, lon, amsl, 0.0)
    await until("goto arrived", lambda: f.near((30.0, 0.0, -15.0), 1.0), 60.0)
    assert await f.telemetry.flight_mode() == FlightMode.HOLD

    await f.offboard.set_position_ned(PositionNedYaw(30.0, 20.0, -12.0, 90.0))
    deadline = time.monotonic() + 10.0
    while True:  # PX4 wants > 1 s of setpoints before OFFBOARD
        try:
            await f.offboard.start()
            break
        except OffboardError:
            if time.monotonic() > deadline:
                raise
            await asyncio.sleep(0.2)
    await until("offboard position", lambda: f.near((30.0, 20.0, -12.0), 1.0), 60.0)
    await f.offboard.stop()

    square = [_item(e, n, 10.0) for e, n in ((0, 0), (40, 0), (40, 40), (0, 40))]
    await f.mission.set_return_to_launch_after_mission(True)
    await f.mission.upload_mission(MissionPlan(square))
    plan = await f.mission.download_mission()
    got = [(i.latitude_deg, i.longitude_deg, i.relative_altitude_m) for i in plan.mission_items]
    want = [(i.latitude_deg, i.longitude_deg, i.relative_altitude_m) for i in square]
    assert got[:4] == [pytest.approx(w, abs=1e-6) for w in want]
    await f.mission.start_mission()

    async def finished() -> bool:
        progress = await f.mission.mission_progress()
        return progress.total > 0 and progress.current == progress.total

    await until("mission progress to the end", finished, 120.0)
    await f.landed_and_disarmed()
    north, east, _ = await f.north_east_down()
    assert math.hypot(north, east) < 2.0, f"landed {north:.1f} N {east:.1f} E of home"
    await f.mission.clear_mission()
    assert (await f.mission.download_mission()).mission_items == []


@pytest.mark.long
def test_mavsdk_goto_offboard_position_and_mission_with_rtl(fleet) -> None:
    asyncio.run(_connected(_url(fleet), _goto_offboard_mission))


async def _fence_breach(f: Flight) -> None:
    corners = [_geo(e, n) for e, n in ((-30, -30), (30, -30), (30, 30), (-30, 30))]
    fence = Polygon([Point(lat, lon) for lat, lon in corners], FenceType.INCLUSION)
    await f.geofence.upload_geofence(GeofenceData([fence], []))
    await f.take_off()
    lat, lon = _geo(0.0, 60.0)
    await f.action.goto_location(lat, lon, DEFAULT_ORIGIN.alt_m + 10.0, 0.0)

    async def returning() -> bool:
        return await f.telemetry.flight_mode() == FlightMode.RETURN_TO_LAUNCH

    await until("fence action RTL", returning, 60.0)
    north, _, _ = await f.north_east_down()
    assert 25.0 < north < 45.0, f"breach answered at {north:.1f} m north"
    await f.landed_and_disarmed()


def test_mavsdk_geofence_breach_is_answered_by_the_fence_action(fleet) -> None:
    asyncio.run(_connected(_url(fleet), _fence_breach))
