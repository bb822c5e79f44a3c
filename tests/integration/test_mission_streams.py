"""From take-off to the end of an episode the ground station asks launched drones to stop the
MAVLink streams it does not read, and for their default rates again when the episode ends: the
frames each link hears per second of fleet time fall to about HEARTBEAT and SYS_STATUS during
the flight and come back for the landing."""

from __future__ import annotations

import uuid
from dataclasses import replace

import pytest

from trisar_gcs.episode.loop import run_episode
from trisar_gcs.episode.variants import Variant
from trisar_gcs.mission.scenario import default_scenario_path, load_scenario
from trisar_gcs.stack.stack import FleetStack, StackConfig

pytestmark = [pytest.mark.integration, pytest.mark.timeout(180)]

QUIET_MAX_PER_S = 6.0  # HEARTBEAT and SYS_STATUS at 1 Hz, the commands' ACKs, a margin
STREAMING_MIN_PER_S = 20.0  # the default streams are about 40 messages a second


def test_unread_streams_stop_for_the_flight_and_come_back_for_the_landing() -> None:
    base = load_scenario(default_scenario_path())
    scenario = replace(base, thresholds=replace(base.thresholds, max_steps=40))
    config = StackConfig.for_scenario(scenario, f"streams{uuid.uuid4().hex[:8]}")
    with FleetStack(config) as stack:
        marks: dict[str, tuple[float, list[int]]] = {}

        def mark(phase: str) -> None:
            marks[phase] = (stack.clock.sim_time_s, [link.frames_in for link in stack.links])

        fleet = stack.episode_fleet([a.agent_id for a in scenario.agents], on_phase=mark)
        run_episode(scenario, Variant.FULL, 3, fleet, backend="jsbsim")
        mark("landed")

    def per_second(first: str, last: str) -> list[float]:
        (t0, f0), (t1, f1) = marks[first], marks[last]
        return [(b - a) / (t1 - t0) for a, b in zip(f0, f1, strict=True)]

    flying = per_second("mission", "landing")
    landing = per_second("landing", "landed")
    assert marks["landed"][0] - marks["landing"][0] > 2.0  # a landing long enough to count
    assert all(rate < QUIET_MAX_PER_S for rate in flying), flying
    assert all(rate > STREAMING_MIN_PER_S for rate in landing), landing
