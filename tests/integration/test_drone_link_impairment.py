"""A drone with an impaired radio: the loss and delay a client measures are what was asked.

A pymavlink client pings a realtime drone whose radio loses 10 % each way and delays 50 ms each
way (--link-up / --link-down): PARAM_REQUEST_READ by index, 40 a second, each answered by one
PARAM_VALUE. About 0.9 x 0.9 = 81 % of the pings must come back, after about 100 ms (plus the
drone's 50 Hz loop, which releases what is due once a pass, and the client's polling). Then the
default mission, flown by `trisar run` in realtime through 10 % loss and 100 ms each way,
completes, with no failsafe, and its record keeps the radio's settings.
"""

from __future__ import annotations

import statistics
import time
import uuid
from pathlib import Path

import numpy as np
import pytest
from pymavlink import mavutil

from tests.integration.mission_helpers import run_trisar
from trisar_fleet.contract.frames import GeodeticOrigin
from trisar_fleet.contract.link_impairment import LinkImpairment
from trisar_gcs.episode.record import read_record
from trisar_gcs.stack.stack import FleetStack, StackConfig

pytestmark = [pytest.mark.integration, pytest.mark.timeout(240)]
PINGS = 200
PERIOD_S = 0.025
RADIO = "loss=0.1,latency_ms=50"


def test_measured_loss_and_round_trip_match_the_radio_asked_for(fleet) -> None:
    drone = fleet(
        count=1, extra_args=(f"--link-up={RADIO}", f"--link-down={RADIO}", "--link-seed=11")
    ).drones[0]
    conn = mavutil.mavlink_connection(
        f"udpin:{drone.gcs_host}:{drone.gcs_port}", source_system=255, source_component=190
    )
    try:
        hb = conn.wait_heartbeat(timeout=15)
        assert hb is not None
        conn.mav.param_request_read_send(1, 1, b"", 0)
        first = conn.recv_match(type="PARAM_VALUE", blocking=True, timeout=5)
        while first is None:  # the request or its answer may be lost: ask again
            conn.mav.param_request_read_send(1, 1, b"", 0)
            first = conn.recv_match(type="PARAM_VALUE", blocking=True, timeout=1)
        count = int(first.param_count)
        sent_at: dict[int, float] = {}
        rtts: list[float] = []
        next_send = time.monotonic()
        k = 0
        deadline = time.monotonic() + PINGS * PERIOD_S + 2.0
        while time.monotonic() < deadline:
            now = time.monotonic()
            if k < PINGS and now >= next_send:
                index = k % count
                sent_at[index] = now
                conn.mav.param_request_read_send(1, 1, b"", index)
                k += 1
                next_send += PERIOD_S
            msg = conn.recv_match(type="PARAM_VALUE", blocking=True, timeout=0.005)
            if msg is not None and msg.param_index in sent_at:
                rtts.append(time.monotonic() - sent_at.pop(msg.param_index))
    finally:
        conn.close()
    answered = len(rtts) / PINGS
    assert answered == pytest.approx(0.81, abs=0.08)  # binomial sd 0.028
    assert 0.095 <= statistics.median(rtts) <= 0.16
    assert min(rtts) >= 0.095


@pytest.mark.long
def test_default_mission_completes_over_a_lossy_slow_radio_in_realtime(tmp_path: Path) -> None:
    radio = "loss=0.1,latency_ms=100"
    out = tmp_path / "lossy"
    done = run_trisar(
        [
            "run",
            "--backend",
            "jsbsim",
            "--clock",
            "realtime",
            f"--link-up={radio}",
            f"--link-down={radio}",
            "--link-seed=3",
            "--no-plot",
            "--out",
            str(out),
        ],
        timeout_s=200.0,
    )
    assert done.returncode == 0, done.stderr[-2000:]
    rec = read_record(out)
    assert rec["completed"] is True
    link = rec["backend_info"]["link"]
    assert link["seed"] == 3
    assert link["up"]["loss"] == link["down"]["loss"] == 0.1
    assert link["up"]["latency_ms"] == link["down"]["latency_ms"] == 100.0
    assert "Failsafe" not in done.stderr, done.stderr[-2000:]


def test_lockstep_over_a_lossy_radio_is_reproducible_across_a_reset() -> None:
    """The same seed gives bit-identical flights: fresh, and after a sim reset of the fleet."""
    config = StackConfig(
        fleet=f"radio{uuid.uuid4().hex[:8]}",
        spawns_enu_m=((-3.0, 2.0, 0.0), (-3.0, -2.0, 0.0)),
        origin=GeodeticOrigin(-35.363261, 149.165230, 584.0),
        link_up=LinkImpairment(loss=0.2, latency_s=0.15, jitter_s=0.05),
        link_down=LinkImpairment(loss=0.1, latency_s=0.1),
        link_seed=5,
    )
    start = np.array([(-3.0, 2.0, 10.0), (-3.0, -2.0, 10.5)])
    vel = np.array([(1.5, -0.7, 0.3), (-0.4, 1.1, -0.2)])

    def episode(stack: FleetStack) -> list[np.ndarray]:
        fleet = stack.episode_fleet(("UAV_1", "UAV_2"), land_at_finish=False)
        track = [np.asarray(fleet.bring_to_start(start).pos_enu_m)]
        for _ in range(40):
            fleet.send_setpoints(vel)
            track.append(np.asarray(fleet.step().pos_enu_m))
        return track

    with FleetStack(config) as stack:
        fresh = episode(stack)
        stack.reset("again")
        again = episode(stack)
    assert len(fresh) == len(again)
    for k, (a, b) in enumerate(zip(fresh, again, strict=True)):
        assert np.array_equal(a, b), f"step {k}: {a} != {b}"
    assert np.linalg.norm(fresh[-1] - start) > 3.0  # it really flew, setpoints got through
