"""One fleet of drone processes, reset between episodes (no process restarts): every variant
completes on JSBSim in lockstep, the same seed gives the same episode exactly (record and
trajectories), a different seed different jitter."""

from __future__ import annotations

import uuid
from collections.abc import Iterator

import numpy as np
import pytest

from trisar_gcs.episode.loop import run_episode
from trisar_gcs.episode.result import EpisodeResult
from trisar_gcs.episode.variants import PAPER_VARIANTS, Variant
from trisar_gcs.mission.scenario import Scenario, TargetType, default_scenario_path, load_scenario
from trisar_gcs.stack.stack import FleetStack, StackConfig

pytestmark = [pytest.mark.integration, pytest.mark.timeout(240)]

EPISODES = (
    ("a", 5, Variant.FULL),
    ("b", 5, Variant.FULL),
    ("c", 6, Variant.FULL),
    *((v.name, 3, v) for v in (Variant.NO_GA, Variant.NO_REPULSION, Variant.FLOOR)),
    ("wind", 5, Variant.FULL),
)
WIND_ENU_M_S = (4.0, -2.0, 0.0)


@pytest.fixture(scope="module")
def flights() -> Iterator[tuple[Scenario, dict[str, EpisodeResult], list[list[int]], dict]]:
    """Seeds 5, 5, 6 (full) and the other variants on one lockstep fleet, reset before each."""
    scenario = load_scenario(default_scenario_path())
    config = StackConfig.for_scenario(scenario, f"det{uuid.uuid4().hex[:10]}")
    results: dict[str, EpisodeResult] = {}
    infos: dict[str, dict] = {}
    pids: list[list[int]] = []
    with FleetStack(config) as stack:
        assert stack.launcher is not None
        for name, seed, variant in EPISODES:
            if name == "wind":
                stack.set_wind(WIND_ENU_M_S)
            stack.reset(f"episode-{name}")
            pids.append([p.pid for p in stack.launcher.procs if p.poll() is None])
            fleet = stack.episode_fleet([a.agent_id for a in scenario.agents], land_at_finish=False)
            results[name] = run_episode(scenario, variant, seed, fleet, backend="jsbsim")
            infos[name] = fleet.record_info()
    yield scenario, results, pids, infos


def test_fleet_is_reset_not_restarted(flights: tuple) -> None:
    _, _, pids, _ = flights
    assert len(pids[0]) == 5 and all(p == pids[0] for p in pids)


@pytest.mark.parametrize("variant", PAPER_VARIANTS.values(), ids=list(PAPER_VARIANTS))
def test_every_variant_completes(flights: tuple, variant: Variant) -> None:
    _, results, _, _ = flights
    name = "a" if variant is Variant.FULL else variant.name
    rec = results[name].record
    assert rec.variant == variant.name and rec.completed and 0 < rec.steps < 1000
    assert rec.allocation.allocator == variant.allocator
    assert rec.start_phase.sim_time_s > 0.0


def test_same_seed_gives_identical_record_and_trajectories(flights: tuple) -> None:
    _, results, _, _ = flights
    a, b = results["a"], results["b"]
    assert a.record.deterministic_dict() == b.record.deterministic_dict()
    assert a.trajectories.keys() == b.trajectories.keys()
    for key, value in a.trajectories.items():
        assert np.array_equal(value, b.trajectories[key]), key
    assert a.record.steps > 50  # a real episode, not an empty one


def test_different_seed_gives_different_jitter(flights: tuple) -> None:
    scenario, results, _, _ = flights
    a, c = results["a"].record, results["c"].record
    kinds = {t.target_id: t.target_type for t in scenario.targets}
    ground = [t for t, k in kinds.items() if k is TargetType.GROUND]
    rooftop = [t for t, k in kinds.items() if k is TargetType.ROOFTOP]
    assert all(a.targets[t].pos_enu_m != c.targets[t].pos_enu_m for t in ground)
    assert all(a.targets[t].pos_enu_m == c.targets[t].pos_enu_m for t in rooftop)
    assert a.deterministic_dict() != c.deterministic_dict()


def test_wind_set_on_the_fleet_holds_after_the_reset(flights: tuple) -> None:
    _, results, _, infos = flights
    assert infos["a"]["wind_enu_m_s"] == [0.0, 0.0, 0.0]
    assert infos["wind"]["wind_enu_m_s"] == list(WIND_ENU_M_S)
    calm, windy = results["a"].trajectories, results["wind"].trajectories
    n = min(len(calm["t_s"]), len(windy["t_s"]))
    drift = np.abs(calm["pos_enu_m"][:n] - windy["pos_enu_m"][:n]).max()
    assert drift > 0.05, "the same seed in wind flew the calm episode's path"
