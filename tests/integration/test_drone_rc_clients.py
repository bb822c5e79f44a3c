"""RC from real clients against real drones (docs/manual-flight.md): DroneKit, MAVProxy, MAVSDK.

- DroneKit (ArduCopter): `vehicle.channels` shows the neutral transmitter, `channels.overrides`
  moves them, an empty dict releases them, and a single override lapses after RC_OVERRIDE_TIME.
- MAVProxy headless (ArduCopter): `rc 3 1500` before LOITER keeps the copter at its altitude, as
  the Copter SITL tutorial does; `rc 3 1800` climbs.
- MAVSDK (PX4): `manual_control` inputs, `start_position_control` (POSCTL), the stick moves the
  vehicle along its heading; when the inputs stop, the manual-control loss returns it home.

Sim time comes from the vehicle's own messages; the drones run faster than real time.
"""

from __future__ import annotations

import asyncio
import math
import socket
import time
from pathlib import Path

import pytest

from tests.conftest import find_free_port
from tests.integration.mavproxy import MavproxyConsole
from tests.integration.plan_helpers import until
from tests.integration.pymavlink_gcs import PymavlinkGcs
from trisar_fleet.contract.personality import Personality

pytestmark = [pytest.mark.integration, pytest.mark.timeout(150)]
SPEEDUP = 4.0


def test_dronekit_channels_and_overrides(fleet) -> None:
    dronekit = pytest.importorskip("dronekit")
    drone = fleet(count=1, speedup=SPEEDUP).drones[0]
    vehicle = dronekit.connect(
        f"udpin:{drone.gcs_host}:{drone.gcs_port}", wait_ready=True, timeout=60
    )
    stamps: list[tuple[int, int, int]] = []  # (time_boot_ms, channel 1, channel 2)

    @vehicle.on_message("RC_CHANNELS")
    def _rc(_self, _name, msg) -> None:
        stamps.append((msg.time_boot_ms, msg.chan1_raw, msg.chan2_raw))

    try:
        until("RC_CHANNELS", lambda: vehicle.channels["3"] is not None, 10.0)
        assert [vehicle.channels[c] for c in "1234"] == [1500, 1500, 1000, 1500]
        assert (vehicle.channels["16"], vehicle.channels["17"]) == (1500, 65535)  # 16 channels
        vehicle.channels.overrides = {"1": 1600, "3": 1500}
        until(
            "overrides shown",
            lambda: (vehicle.channels["1"], vehicle.channels["3"]) == (1600, 1500),
            10.0,
        )
        t_clear = stamps[-1][0]
        vehicle.channels.overrides = {}  # DroneKit sends 0: release, at once (no lapse)
        until(
            "released", lambda: (vehicle.channels["1"], vehicle.channels["3"]) == (1500, 1000), 10.0
        )

        released = min(t for t, ch1, _ in stamps if t > t_clear and ch1 == 1500)
        assert released - t_clear <= 1500  # within a stream period or two, not the 3 s lapse

        vehicle.channels.overrides = {"2": 1400}  # sent once: it lapses after RC_OVERRIDE_TIME
        until("pitch override", lambda: vehicle.channels["2"] == 1400, 10.0)
        first = next(t for t, _, ch2 in stamps if ch2 == 1400)
        until("override lapsed", lambda: vehicle.channels["2"] == 1500, 20.0)
        lapsed = next(t for t, _, ch2 in stamps if t > first and ch2 == 1500)
        assert 2.0 <= (lapsed - first) / 1000.0 <= 4.5  # RC_OVERRIDE_TIME 3 s, 2 Hz stream
    finally:
        vehicle.close()


def test_mavproxy_rc_3_1500_keeps_loiter_at_altitude(fleet, tmp_path: Path) -> None:
    pytest.importorskip("MAVProxy")
    drone = fleet(count=1, speedup=2.0).drones[0]  # MAVProxy heartbeats at 1 Hz wall
    out_port = find_free_port(socket.SOCK_DGRAM)
    with MavproxyConsole(f"udpin:{drone.gcs_host}:{drone.gcs_port}", out_port, tmp_path) as proxy:
        gcs = PymavlinkGcs("127.0.0.1", out_port)
        try:
            gcs.connect(30.0)
            gcs.wait(
                "prearm",
                lambda: (
                    "SYS_STATUS" in gcs.last
                    and gcs.last["SYS_STATUS"].onboard_control_sensors_health & (1 << 28)
                ),
                30.0,
            )
            proxy.send("rc 3 1500")
            gcs.wait(
                "rc 3 1500",
                lambda: "RC_CHANNELS" in gcs.last and gcs.last["RC_CHANNELS"].chan3_raw == 1500,
                15.0,
            )
            for command in ("mode guided", "arm throttle", "takeoff 10"):
                proxy.send(command)
            gcs.wait(
                "10 m", lambda: "GLOBAL_POSITION_INT" in gcs.last and gcs.rel_alt_m() > 9.5, 40.0
            )
            proxy.send("mode loiter")
            gcs.wait("LOITER", lambda: gcs.mode() == "LOITER", 10.0)
            t_loiter = _sim_s(gcs)
            gcs.wait("settled", lambda: _sim_s(gcs) > t_loiter + 2.0, 20.0)  # climb braked
            t0, alt0 = _sim_s(gcs), gcs.rel_alt_m()
            gcs.wait("4 s in LOITER", lambda: _sim_s(gcs) > t0 + 4.0, 20.0)
            assert abs(gcs.rel_alt_m() - alt0) < 0.5  # mid throttle: the altitude holds
            proxy.send("rc 3 1800")
            gcs.wait("climbing", lambda: gcs.rel_alt_m() > alt0 + 3.0, 20.0)
            assert gcs.mode() == "LOITER"
        finally:
            gcs.close()


def _sim_s(gcs: PymavlinkGcs) -> float:
    return gcs.last["GLOBAL_POSITION_INT"].time_boot_ms / 1000.0


def test_mavsdk_manual_control_in_posctl(fleet) -> None:
    drone = fleet(count=1, personality=Personality.PX4, speedup=SPEEDUP).drones[0]
    asyncio.run(_mavsdk_manual_flight(f"udpin://{drone.gcs_host}:{drone.gcs_port}"))


async def _mavsdk_manual_flight(url: str) -> None:
    from mavsdk.asyncio import ComponentType, Configuration, Mavsdk
    from mavsdk.asyncio.plugins.action import ActionAsync
    from mavsdk.asyncio.plugins.manual_control import ManualControlAsync
    from mavsdk.asyncio.plugins.telemetry import TelemetryAsync
    from mavsdk.plugins.telemetry import FlightMode

    from tests.integration.mavsdk_flight import until as until_async

    config = Configuration.create_with_component_type(ComponentType.GROUND_STATION)
    async with Mavsdk(config) as sdk:
        await sdk.add_any_connection(url)
        system = await sdk.first_autopilot(timeout_s=15.0)
        assert system is not None
        action, telemetry, manual = (
            ActionAsync(system),
            TelemetryAsync(system),
            ManualControlAsync(system),
        )
        try:
            await until_async("health_all_ok", telemetry.health_all_ok, 20.0)
            await action.arm()
            await action.takeoff()

            async def high() -> bool:
                return (await telemetry.position()).relative_altitude_m > 9.0

            await until_async("take-off", high, 30.0)

            async def sticks(x: float, what: str, check) -> None:
                deadline = time.monotonic() + 30.0
                while not await check():
                    assert time.monotonic() < deadline, what
                    await manual.set_manual_control_input(x, 0.0, 0.5, 0.0)
                    await asyncio.sleep(0.05)

            async def posctl() -> bool:
                return await telemetry.flight_mode() == FlightMode.POSCTL

            for _ in range(5):
                await manual.set_manual_control_input(0.0, 0.0, 0.5, 0.0)
                await asyncio.sleep(0.05)
            await manual.start_position_control()
            await sticks(0.0, "POSCTL", posctl)
            yaw = math.radians((await telemetry.heading()).heading_deg)
            start = (await telemetry.position_velocity_ned()).position

            async def moved() -> bool:
                p = (await telemetry.position_velocity_ned()).position
                along = (p.north_m - start.north_m) * math.cos(yaw) + (
                    p.east_m - start.east_m
                ) * math.sin(yaw)
                return along > 8.0

            await sticks(1.0, "moved 8 m along the heading", moved)  # x forward
            p = (await telemetry.position_velocity_ned()).position
            across = -(p.north_m - start.north_m) * math.sin(yaw) + (
                p.east_m - start.east_m
            ) * math.cos(yaw)
            assert abs(across) < 1.5 and abs(p.down_m - start.down_m) < 1.0

            async def returning() -> bool:  # inputs stopped: COM_RC_LOSS_T, NAV_RCL_ACT 2
                return await telemetry.flight_mode() == FlightMode.RETURN_TO_LAUNCH

            await until_async("manual-control loss RTL", returning, 15.0)
        finally:
            for plugin in (action, telemetry, manual):
                plugin.destroy()
