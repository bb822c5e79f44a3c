"""MAVProxy (headless, commands on its stdin) loads plans into a real drone and flies them.

`wp load` then `auto`, `fence load`, `rally load`, `guided LAT LON ALT`, as an ArduPilot SITL user
types them. A project link on MAVProxy's --out port watches: it waits for the vehicle's
MISSION_ACKs, reads the stored lists back once MAVProxy is idle, and follows the flight.
"""

from __future__ import annotations

import socket
from pathlib import Path
from typing import Any

import pytest
from pymavlink.dialects.v20 import common as mavlink2

from tests.conftest import find_free_port
from tests.integration.mavproxy import MavproxyConsole
from tests.integration.plan_helpers import METROPOLIS_ORIGIN, MISSION_FILES, latlon, until
from trisar_gcs.links.mavlink_link import MavlinkLink
from trisar_gcs.links.navigator import Navigator
from trisar_gcs.plans import MissionType, load_plan

pytest.importorskip("MAVProxy")
pytestmark = [pytest.mark.integration, pytest.mark.timeout(240)]
SPEEDUP = 4.0
ALT_M = 10.0


def test_mavproxy_loads_plans_and_flies_guided_and_auto(fleet, tmp_path: Path) -> None:
    drone = fleet(count=1, speedup=SPEEDUP, origin=METROPOLIS_ORIGIN).drones[0]
    out_port = find_free_port(socket.SOCK_DGRAM)
    master = f"udpin:{drone.gcs_host}:{drone.gcs_port}"
    plan = load_plan(MISSION_FILES / "square.plan")
    with (
        MavproxyConsole(master, out_port, tmp_path) as proxy,
        MavlinkLink(f"udpin:127.0.0.1:{out_port}") as link,
        Navigator(link) as nav,
    ):
        link.wait_heartbeat(30.0)
        acks: list[Any] = []
        link.subscribe(frozenset({mavlink2.MAVLINK_MSG_ID_MISSION_ACK}), acks.append)
        for command, kind in (
            (f"wp load {MISSION_FILES / 'square.waypoints'}", MissionType.MISSION),
            (f"fence load {MISSION_FILES / 'square_fence.waypoints'}", MissionType.FENCE),
            (f"rally load {MISSION_FILES / 'square_rally.waypoints'}", MissionType.RALLY),
        ):
            acks.clear()
            proxy.send(command)

            def accepted(kind: MissionType = kind) -> bool:
                nav.pump(0.05)
                return any(a.mission_type == kind.value and a.type == 0 for a in acks)

            until(f"{command}: MISSION_ACK ACCEPTED", accepted, 30.0, step_s=0.0)
        stored = nav.download()
        assert [i.command for i in stored.mission] == [i.command for i in plan.mission]
        assert [(i.command, i.param1) for i in stored.fence] == [
            (i.command, i.param1) for i in plan.fence
        ]
        assert len(stored.rally) == len(plan.rally) == 2

        for command in ("mode guided", "arm throttle"):
            proxy.send(command)
        nav.wait_for("armed", lambda: link.heartbeat is not None and link.heartbeat.armed, 30.0)
        proxy.send(f"takeoff {ALT_M}")
        nav.wait_for(
            "take-off altitude",
            lambda: nav.position is not None and nav.position.relative_alt_m > ALT_M - 0.5,
            60.0,
        )
        lat, lon = latlon(-20.0, 20.0)
        proxy.send(f"guided {lat:.7f} {lon:.7f} {ALT_M}")
        assert nav.wait_arrival(lat, lon, ALT_M, radius_m=1.0, timeout_s=60.0) <= 1.0

        proxy.send("auto")
        last_seq = len(plan.mission)  # ArduCopter: home is seq 0
        nav.wait_mission_end(last_seq, timeout_s=120.0)
        corners = {seq for seq, item in enumerate(plan.mission, 1) if item.command == 16}
        assert corners <= set(nav.reached)
        assert link.heartbeat is not None and link.heartbeat.custom_mode == 3  # still AUTO
