"""Faults: a drone process killed mid-mission is noticed within 3 s and its targets re-allocated;
a ground station that dies leaves the vehicles to their failsafes (hold, then RTL or land)."""

from __future__ import annotations

import math
import os
import signal
import subprocess
import time
import uuid
from pathlib import Path

import pytest

from tests.integration.conftest import FleetFactory
from tests.integration.mission_helpers import TRISAR
from trisar_fleet.contract.clock import ClockMode
from trisar_fleet.contract.zenoh_config import ZenohMode, ZenohSettings
from trisar_gcs.episode.loop import run_episode
from trisar_gcs.episode.variants import Variant
from trisar_gcs.links.bus import Bus, FleetView
from trisar_gcs.mission.scenario import Role, default_scenario_path, load_scenario
from trisar_gcs.stack.stack import FleetStack, StackConfig

pytestmark = [pytest.mark.integration, pytest.mark.timeout(180)]

KILL_AT_STEP = 40
STALL_BOUND_S = 3.0  # a vehicle that answers no tick for this long is lost (docs: lockstep)


@pytest.mark.parametrize("how", [signal.SIGKILL, signal.SIGSTOP], ids=["killed", "hung"])
def test_lost_drone_is_noticed_and_its_targets_reallocated(how: signal.Signals) -> None:
    """Killed: its liveliness token goes at once. Hung: it misses ticks (and heartbeats)."""
    scenario = load_scenario(default_scenario_path())
    victim = next(i for i, a in enumerate(scenario.agents) if a.role is Role.SEARCH)
    victim_id = scenario.agents[victim].agent_id
    config = StackConfig.for_scenario(scenario, f"kill{uuid.uuid4().hex[:10]}")
    killed_at: list[float] = []
    with FleetStack(config) as stack:
        assert stack.launcher is not None
        proc = stack.launcher.procs[victim]
        fleet = stack.episode_fleet([a.agent_id for a in scenario.agents])

        def kill_mid_mission(step: int, reached: int, total: int) -> None:
            if step == KILL_AT_STEP:
                os.killpg(proc.pid, how)
                killed_at.append(time.monotonic())

        result = run_episode(
            scenario, Variant.FULL, 2, fleet, backend="jsbsim", progress=kill_mid_mission
        )
        os.killpg(proc.pid, signal.SIGKILL)  # a hung one would hold up the orderly stop
        assert proc.wait(timeout=5) == -signal.SIGKILL
    rec = result.record
    assert killed_at, "the episode ended before the kill"
    assert rec.completed, "the mission completes without the lost drone"
    lost_step = rec.vehicles[victim_id].lost_at_step
    assert lost_step is not None and KILL_AT_STEP < lost_step <= KILL_AT_STEP + 30
    assert [r.lost_vehicle for r in rec.reallocations] == [victim_id]
    realloc = rec.reallocations[0]
    assert realloc.allocation is not None and realloc.task_ids
    assert victim_id not in realloc.allocation.assignment
    reached_by = {
        t.reached_by
        for t in rec.targets.values()
        if t.reached_step is not None and t.reached_step > lost_step
    }
    assert victim_id not in reached_by
    (loss,) = fleet.losses
    assert loss.system_id == victim + 1
    # Killed: the token goes, and that is what is reported. Hung: lost when the 3 s tick bound
    # runs out (counted from the next tick, published just after the signal), never sooner;
    # load can only make it later, so only the floor is asserted.
    late = loss.wall_s - killed_at[0]
    if how is signal.SIGSTOP:
        assert loss.reason.startswith("no state for lockstep tick"), loss.reason
        assert late >= STALL_BOUND_S - 0.05, f"declared lost after {late:.2f} s"
    else:
        assert loss.reason == "liveliness token gone"
    assert fleet.record_info()["losses"][0]["reason"] == loss.reason


def test_killed_process_of_two_vehicles_loses_both_and_reallocates_the_searcher() -> None:
    """Two vehicles per process: killing the one of UAV_3 (search) and UAV_4 (relay) loses
    exactly those two, by their tokens, and UAV_3's targets go to the searchers left."""
    scenario = load_scenario(default_scenario_path())
    ids = [a.agent_id for a in scenario.agents]
    searcher = 2
    assert scenario.agents[searcher].role is Role.SEARCH
    assert scenario.agents[searcher + 1].role is Role.RELAY
    config = StackConfig.for_scenario(
        scenario, f"kill2{uuid.uuid4().hex[:10]}", vehicles_per_process=2
    )
    with FleetStack(config) as stack:
        assert stack.launcher is not None and len(stack.launcher.procs) == 3
        proc = stack.launcher.process_of(searcher)
        assert stack.launcher.process_of(searcher + 1) is proc
        fleet = stack.episode_fleet(ids)

        def kill_mid_mission(step: int, reached: int, total: int) -> None:
            if step == KILL_AT_STEP:
                os.killpg(proc.pid, signal.SIGKILL)

        result = run_episode(
            scenario, Variant.FULL, 2, fleet, backend="jsbsim", progress=kill_mid_mission
        )
        assert proc.wait(timeout=5) == -signal.SIGKILL
    rec = result.record
    assert rec.completed, "the mission completes without the two lost vehicles"
    lost = {vid: v.lost_at_step for vid, v in rec.vehicles.items() if v.lost_at_step is not None}
    assert sorted(lost) == [ids[searcher], ids[searcher + 1]]
    assert all(KILL_AT_STEP < step <= KILL_AT_STEP + 30 for step in lost.values())
    assert sorted(loss.system_id for loss in fleet.losses) == [searcher + 1, searcher + 2]
    assert {loss.reason for loss in fleet.losses} == {"liveliness token gone"}
    assert [r.lost_vehicle for r in rec.reallocations] == [ids[searcher]]
    (realloc,) = rec.reallocations
    assert realloc.allocation is not None and realloc.task_ids
    assert not set(realloc.allocation.assignment) & set(lost)


def _track(view: FleetView, history: dict[int, list[tuple[str, float]]]) -> None:
    """Append each vehicle's (what, speed m/s): its mode, or "down" once landed and disarmed."""
    for vid, state in view.latest().items():
        speed = math.dist(state.vel_enu_m_s, (0.0, 0.0, 0.0))
        what = "down" if state.landed and not state.armed else state.mode
        history.setdefault(vid, []).append((what, speed))


FAILSAFE_ENDS = ("rtl", "land", "down")  # a vehicle already on the ground just disarms


@pytest.mark.long
def test_dead_gcs_leaves_vehicles_to_their_failsafes(
    fleet: FleetFactory, zenoh_router: str, fleet_name: str, tmp_path: Path
) -> None:
    launcher = fleet(
        count=5,
        clock=ClockMode.REALTIME,
        speedup=1.0,
        spawns=load_scenario(default_scenario_path()).ground_spawns_enu_m(),
    )
    base = launcher.spec.mavlink_port_base
    assert base is not None
    urls = [f"--mavlink=udpin:127.0.0.1:{base + 10 * i}" for i in range(5)]
    with Bus(ZenohSettings(mode=ZenohMode.CLIENT, connect=(zenoh_router,))) as bus:
        view = FleetView(bus, fleet_name)
        gcs = subprocess.Popen(
            [
                *TRISAR,
                "gcs",
                *urls,
                "--fleet",
                fleet_name,
                "--zenoh-connect",
                zenoh_router,
                "--out",
                str(tmp_path / "gcs"),
            ],
            stdout=subprocess.DEVNULL,
            stderr=subprocess.DEVNULL,
            start_new_session=True,
        )
        try:
            assert view.wait_until(
                lambda latest, _: (
                    len(latest) == 5
                    and all(s.mode == "guided" and s.pos_enu_m[2] > 8.0 for s in latest.values())
                    and any(math.dist(s.vel_enu_m_s, (0, 0, 0)) > 3.0 for s in latest.values())
                ),
                60.0,
            ), "the GCS did not get the fleet flying its mission"
            os.killpg(gcs.pid, signal.SIGKILL)
            gcs.wait(timeout=5)
            history: dict[int, list[tuple[str, float]]] = {}

            def failsafe_done(latest: dict, _: object) -> bool:
                _track(view, history)
                return len(history) == 5 and all(
                    any(what in FAILSAFE_ENDS for what, _ in seq) for seq in history.values()
                )

            assert view.wait_until(failsafe_done, 30.0), "no failsafe within 30 s: " + str(
                {vid: sorted({mode for mode, _ in seq}) for vid, seq in history.items()}
            )
        finally:
            if gcs.poll() is None:
                os.killpg(gcs.pid, signal.SIGKILL)
                gcs.wait()
            view.close()
    moving = {vid: seq for vid, seq in history.items() if seq[0][1] > 2.0}
    assert moving, "killed while every vehicle hovered"
    for vid, seq in moving.items():
        # Setpoints stop: after GUID_TIMEOUT the vehicle brakes to hold (ArduCopter stays in
        # GUIDED doing so); the GCS-loss failsafe (FS_GCS_TIMEOUT) then takes it home or down.
        first_failsafe = next(i for i, (what, _) in enumerate(seq) if what in FAILSAFE_ENDS)
        before = [speed for mode, speed in seq[:first_failsafe] if mode in ("guided", "hold")]
        assert before and min(before[-5:]) < 0.7 * max(before), (
            f"vehicle {vid} did not brake before its failsafe: speeds {before[::10]}"
        )
