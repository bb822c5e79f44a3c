"""One MAVSDK (4.x, in-process) flight, shared by the direct and the MAVProxy-routed tests.

connect (udpin) -> health_all_ok -> arm -> take off to 10 m -> offboard (PX4) / guided (ArduCopter)
velocity 5 m/s north until 20 m north of where it started -> stop -> land -> auto-disarm. Every
wait is bounded polling; the result holds what telemetry showed (cruise speed, drift, landed
state, armed flag), so a vehicle that ignores a setpoint or never disarms by itself shows it.
Nothing in the leg is timed on the wall clock: the vehicle's own speed is measured instead.
"""

from __future__ import annotations

import asyncio
import contextlib
import math
import time
from collections.abc import Awaitable, Callable
from dataclasses import dataclass

from mavsdk.asyncio import ComponentType, Configuration, Mavsdk
from mavsdk.asyncio.plugins.action import ActionAsync
from mavsdk.asyncio.plugins.offboard import OffboardAsync
from mavsdk.asyncio.plugins.param import ParamAsync
from mavsdk.asyncio.plugins.telemetry import TelemetryAsync
from mavsdk.plugins.offboard import OffboardError, VelocityNedYaw
from mavsdk.plugins.telemetry import LandedState

TAKEOFF_ALT_M = 10.0
NORTH_SPEED_M_S = 5.0
NORTH_LEG_M = 20.0
CRUISE_FROM_M = 10.0  # past the acceleration (5 m/s reached within ~3 m), before the stop


@dataclass(frozen=True)
class FlightResult:
    """What the flight measured."""

    system_id: int
    autopilot: str
    takeoff_alt_m: float
    north_moved_m: float
    cruise_north_m_s: float
    max_east_drift_m: float
    max_alt_error_m: float
    landed: bool
    disarmed: bool
    mis_takeoff_alt: float | None


async def until(what: str, check: Callable[[], Awaitable[bool]], timeout_s: float) -> None:
    """Poll check() every 50 ms until true; raise TimeoutError naming `what`."""
    deadline = time.monotonic() + timeout_s
    while not await check():
        if time.monotonic() > deadline:
            raise TimeoutError(f"MAVSDK flight: {what} not within {timeout_s} s")
        await asyncio.sleep(0.05)


async def fly(url: str, px4: bool, speedup: float) -> FlightResult:
    """Fly the sequence above through a MAVSDK connection to `url` and report."""
    config = Configuration.create_with_component_type(ComponentType.GROUND_STATION)
    async with Mavsdk(config) as sdk:
        await sdk.add_any_connection(url)
        system = await sdk.first_autopilot(timeout_s=15.0)
        assert system is not None, "MAVSDK found no autopilot"
        action, telemetry = ActionAsync(system), TelemetryAsync(system)
        offboard, param = OffboardAsync(system), ParamAsync(system)
        try:
            return await _fly(system, action, telemetry, offboard, param, px4, speedup)
        finally:
            for plugin in (action, telemetry, offboard, param):
                plugin.destroy()


async def _fly(system, action, telemetry, offboard, param, px4: bool, speedup: float):  # noqa: PLR0917
    sysid = await system.get_system_id()
    autopilot = (await system.autopilot_type()).name
    await until("health_all_ok", telemetry.health_all_ok, 20.0)
    await action.set_takeoff_altitude(TAKEOFF_ALT_M)
    mis = await param.get_param_float("MIS_TAKEOFF_ALT") if px4 else None
    await action.arm()
    await action.takeoff()

    async def high() -> bool:
        return (await telemetry.position()).relative_altitude_m > TAKEOFF_ALT_M - 0.5

    await until("take-off altitude", high, 30.0 / speedup + 10.0)
    alt = (await telemetry.position()).relative_altitude_m
    await offboard.set_velocity_ned(VelocityNedYaw(0.0, 0.0, 0.0, 0.0))
    deadline = time.monotonic() + 10.0
    while True:  # PX4 wants > 1 s of setpoints first; TEMPORARILY_REJECTED until then
        try:
            await offboard.start()
            break
        except OffboardError:
            if time.monotonic() > deadline:
                raise
            await asyncio.sleep(0.2)
    start = (await telemetry.position_velocity_ned()).position
    await offboard.set_velocity_ned(VelocityNedYaw(NORTH_SPEED_M_S, 0.0, 0.0, 0.0))
    cruise: list[float] = []
    drift_m, alt_err_m = 0.0, 0.0

    async def far_enough() -> bool:
        nonlocal drift_m, alt_err_m
        pv = await telemetry.position_velocity_ned()
        north = pv.position.north_m - start.north_m
        drift_m = max(drift_m, abs(pv.position.east_m - start.east_m))
        alt_err_m = max(alt_err_m, abs(pv.position.down_m - start.down_m))
        if north >= CRUISE_FROM_M:
            cruise.append(pv.velocity.north_m_s)
        return north >= NORTH_LEG_M

    await until(f"{NORTH_LEG_M} m north", far_enough, NORTH_LEG_M / NORTH_SPEED_M_S * 5 + 20.0)
    await offboard.set_velocity_ned(VelocityNedYaw(0.0, 0.0, 0.0, 0.0))

    async def stopped() -> bool:
        v = (await telemetry.position_velocity_ned()).velocity
        return abs(v.north_m_s) < 0.2

    await until("stopped", stopped, 20.0)
    north = (await telemetry.position_velocity_ned()).position.north_m - start.north_m
    await offboard.stop()
    await action.land()

    async def on_ground() -> bool:
        return not await telemetry.in_air()

    await until("landed", on_ground, 60.0 / speedup + 10.0)
    landed_state = await telemetry.landed_state()
    landed = landed_state == LandedState.ON_GROUND and (
        (await telemetry.position()).relative_altitude_m < 0.5
    )

    async def disarmed() -> bool:
        return not await telemetry.armed()

    with contextlib.suppress(TimeoutError):  # it must disarm itself: nobody here disarms it
        await until("auto-disarm", disarmed, 10.0)
    cruise_m_s = sorted(cruise)[len(cruise) // 2] if cruise else math.nan
    return FlightResult(
        sysid,
        autopilot,
        alt,
        north,
        cruise_m_s,
        drift_m,
        alt_err_m,
        landed,
        not await telemetry.armed(),
        mis,
    )
