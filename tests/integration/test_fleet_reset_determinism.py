"""A fleet reset between episodes flies like a fresh fleet: same inputs, identical trajectories.

The study runner resets one long-lived fleet per worker (sim/reset) where `trisar run` starts a
fresh one; docs/architecture.md#time says a seed fixes the episode, so both must fly it bit for bit.
Regression of the reset start differing from a fresh start in the last bits (JSBSim IC rounding),
which the episode then amplified (161 steps fresh, 162 and 144 after resets, on the same seed).
"""

from __future__ import annotations

import uuid
from dataclasses import fields, replace

import numpy as np
import pytest

from trisar_fleet.contract.frames import GeodeticOrigin
from trisar_fleet.contract.telemetry import VehicleTelemetry
from trisar_gcs.episode.fleet import FleetSnapshot
from trisar_gcs.stack.stack import FleetStack, StackConfig

pytestmark = [pytest.mark.integration, pytest.mark.timeout(120)]

# Two starts of the metropolis ring whose latitude a repeated IC reset rounded differently.
GROUND_ENU_M = (
    (-3.2360679774997894, 2.351141009169893, 0.0),
    (-3.2360679774997902, -2.351141009169892, 0.0),
)
START_ENU_M = np.array([(x, y, 10.0 + 0.5 * i) for i, (x, y, _) in enumerate(GROUND_ENU_M)])
MISSION_STEPS = 30
VEL_ENU_M_S = np.array([(1.5, -0.7, 0.3), (-0.4, 1.1, -0.2)])


Step = tuple[dict[str, np.ndarray], tuple[VehicleTelemetry, ...]]


def _episode(stack: FleetStack) -> list[Step]:
    """Take off to the start, fly fixed velocities; return every step's snapshot and telemetry.

    The snapshot's every array (positions, velocities, accelerations, battery, alive) and sim
    time, and each vehicle's whole telemetry record (attitude, battery, mode, armed, landed as
    well), less the lockstep tick number, which counts on across resets by design.
    """
    assert stack.view is not None
    fleet = stack.episode_fleet(("UAV_1", "UAV_2"), land_at_finish=False)
    steps: list[Step] = []

    def keep(snap: FleetSnapshot) -> None:
        arrays = {f.name: np.asarray(getattr(snap, f.name)) for f in fields(snap)}
        latest = stack.view.latest()  # type: ignore[union-attr]
        states = tuple(replace(latest[sysid], tick=-1) for sysid in sorted(latest))
        steps.append((arrays, states))

    keep(fleet.snapshot())
    keep(fleet.bring_to_start(START_ENU_M))
    for _ in range(MISSION_STEPS):
        fleet.send_setpoints(VEL_ENU_M_S)
        keep(fleet.step())
    assert fleet.start_report is not None and fleet.start_report.steps > 10
    assert steps[-1][0]["alive"].all()
    return steps


def _assert_same(fresh: list[Step], again: list[Step], what: str) -> None:
    assert len(again) == len(fresh), what
    for k, ((a, sa), (b, sb)) in enumerate(zip(fresh, again, strict=True)):
        assert a.keys() == b.keys()
        for name in a:
            assert np.array_equal(a[name], b[name]), f"{what}: {name} at step {k}"
        assert sa == sb, f"{what}: telemetry differs at step {k}"


def test_episode_after_a_reset_is_bit_identical_to_a_fresh_fleets() -> None:
    """Also with both vehicles in one process (--vehicles-per-process 2): the same episode."""
    fresh: list[Step] = []
    for per_process, resets in ((1, ("second", "third")), (2, ("second",))):
        config = StackConfig(
            fleet=f"rst{uuid.uuid4().hex[:10]}",
            spawns_enu_m=GROUND_ENU_M,
            origin=GeodeticOrigin(-35.363261, 149.165230, 584.0),
            vehicles_per_process=per_process,
        )
        with FleetStack(config) as stack:
            first = _episode(stack)  # as `trisar run` flies: no reset before the first episode
            fresh = fresh or first
            _assert_same(fresh, first, f"{per_process} per process, first episode")
            for episode in resets:
                stack.reset(episode)
                _assert_same(fresh, _episode(stack), f"{per_process} per process, {episode}")
    assert np.linalg.norm(fresh[-1][0]["pos_enu_m"] - START_ENU_M) > 3.0  # it really flew
    modes = {s.mode for _, states in fresh for s in states}
    assert len(modes) >= 2 and all(s.armed for s in fresh[-1][1])  # took off: modes changed
