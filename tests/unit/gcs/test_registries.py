"""Contract of every registered allocator, controller and backend: what the loop relies on.

Each entry of allocation.registry.ALLOCATORS, control.registry.CONTROLLERS and
backends.BACKENDS is checked the same way, so a new one is covered by registering it.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from trisar_gcs.allocation.problem import AllocationProblem
from trisar_gcs.allocation.registry import ALLOCATORS, make_allocator
from trisar_gcs.backends import BACKENDS, StudySlot, launching_backends, study_backends
from trisar_gcs.control.config import ControlConfig, ControlInput
from trisar_gcs.control.geometry import BoxArrays
from trisar_gcs.control.registry import CONTROLLERS, controller
from trisar_gcs.episode.loop import control_config, run_episode
from trisar_gcs.episode.variants import Variant, variant_names
from trisar_gcs.mission.problem import allocation_problem
from trisar_gcs.mission.scenario import Scenario, default_scenario_path, load_scenario


@pytest.fixture(scope="module")
def metropolis() -> Scenario:
    return load_scenario(default_scenario_path())


def _problem(s: Scenario, seed: int) -> AllocationProblem:
    rng = np.random.default_rng(seed)
    agents = [a.agent_id for a in s.search_agents()]
    return allocation_problem(
        s,
        targets=s.jittered_targets(rng),
        agent_pos_enu_m=rng.uniform(-60, 60, (len(agents), 3)),
        battery_pct=rng.uniform(20, 100, len(agents)),
        agent_ids=agents,
    )


@pytest.mark.parametrize("name", sorted(ALLOCATORS))
def test_an_allocator_covers_every_agent_and_assigns_each_target_once(
    metropolis: Scenario, name: str
) -> None:
    problem = _problem(metropolis, 3)
    allocation = make_allocator(name, metropolis.ga).allocate(problem, np.random.default_rng(3))
    assert allocation.allocator == name
    assert set(allocation.assignment) == set(problem.agent_ids)
    assigned = [t for queue in allocation.assignment.values() for t in queue]
    assert len(assigned) == len(set(assigned)) and set(assigned) <= set(problem.task_ids)
    assert np.isfinite(allocation.cost) and allocation.generations >= 0
    assert allocation.time_ms >= 0.0


@pytest.mark.parametrize("name", sorted(ALLOCATORS))
def test_an_allocator_is_deterministic_by_seed(metropolis: Scenario, name: str) -> None:
    problem = _problem(metropolis, 8)
    a, b = (
        make_allocator(name, metropolis.ga).allocate(problem, np.random.default_rng(8))
        for _ in range(2)
    )
    assert (a.assignment, a.cost, a.generations) == (b.assignment, b.cost, b.generations)


def test_an_unknown_allocator_is_refused_by_name() -> None:
    with pytest.raises(ValueError, match="'aco' is not one of auction, cbba, ga, ga-tour, greedy"):
        make_allocator("aco")


def _crowd(seed: int, n: int = 12) -> tuple[ControlInput, ControlConfig]:
    """Agents packed closer than d_safe among two boxes, some without a target."""
    rng = np.random.default_rng(seed)
    pos = rng.uniform(-4.0, 4.0, (n, 3)) + np.array([0.0, 0.0, 10.0])
    state = ControlInput(
        pos,
        rng.uniform(-3.0, 3.0, (n, 3)),
        rng.uniform(-40.0, 40.0, (n, 3)),
        rng.random(n) < 0.75,
    )
    boxes = BoxArrays.from_corners(
        [((3.0, -2.0, 0.0), (8.0, 2.0, 20.0)), ((-9, -9, 0), (-5, -5, 6))]
    )
    return state, ControlConfig(v_max_m_s=5.0, dt_s=0.1, boxes=boxes)


@pytest.mark.parametrize("name", sorted(CONTROLLERS))
@pytest.mark.parametrize("seed", [0, 1, 2])
def test_a_controller_returns_finite_commands_within_v_max(name: str, seed: int) -> None:
    state, config = _crowd(seed)
    vel = controller(name).step(state, config, np.random.default_rng(seed))
    assert vel.shape == (state.count, 3) and np.isfinite(vel).all()
    assert (np.linalg.norm(vel, axis=1) <= config.v_max_m_s + 1e-9).all()


@pytest.mark.parametrize("name", sorted(CONTROLLERS))
def test_a_controller_is_deterministic_by_seed_and_reads_only_its_rng(name: str) -> None:
    state, config = _crowd(4)
    first = controller(name).step(state, config, np.random.default_rng(9))
    np.random.seed(123)  # the global generator must not matter
    second = controller(name).step(state, config, np.random.default_rng(9))
    np.testing.assert_array_equal(first, second)


@pytest.mark.parametrize("name", sorted(CONTROLLERS))
def test_a_controller_flies_a_lone_agent_towards_its_target(name: str) -> None:
    state = ControlInput(
        np.array([[0.0, 0.0, 10.0]]),
        np.zeros((1, 3)),
        np.array([[30.0, 0.0, 10.0]]),
        np.ones(1, bool),
    )
    vel = controller(name).step(state, ControlConfig(5.0, 0.1), np.random.default_rng(0))
    assert vel[0, 0] > 2.5


@pytest.mark.parametrize("name", sorted(CONTROLLERS))
def test_a_controller_takes_an_empty_fleet(name: str) -> None:
    empty = ControlInput(np.zeros((0, 3)), np.zeros((0, 3)), np.zeros((0, 3)), np.zeros(0, bool))
    vel = controller(name).step(empty, ControlConfig(5.0, 0.1), np.random.default_rng(0))
    assert vel.shape == (0, 3)


def test_an_unknown_controller_is_refused_by_name() -> None:
    with pytest.raises(ValueError, match="'warp' is not one of"):
        controller("warp")


def test_the_paper_s_levels_are_today_s_control_step(metropolis: Scenario) -> None:
    from dataclasses import replace

    from trisar_gcs.control.step import control_step

    state, _ = _crowd(6)
    config = control_config(metropolis)
    args = (state.pos_enu_m, state.target_enu_m, state.has_target)
    on = controller("repulsion").step(state, config, np.random.default_rng(2))
    np.testing.assert_array_equal(on, control_step(*args, config, np.random.default_rng(2)))
    bare = replace(
        config, avoidance=replace(config.avoidance, repulsion=False, pso_penalties=False)
    )
    off = controller("off").step(state, config, np.random.default_rng(2))
    np.testing.assert_array_equal(off, control_step(*args, bare, np.random.default_rng(2)))
    assert not np.array_equal(on, off)


def test_every_registered_pair_is_a_runnable_variant() -> None:
    names = variant_names()
    assert names[:4] == ["full", "no-ga", "no-repulsion", "floor"]
    pairs = {(Variant.parse(n).allocator, Variant.parse(n).avoidance) for n in names}
    assert pairs == {(a, c) for a in ALLOCATORS for c in CONTROLLERS}


@pytest.mark.parametrize("name", sorted(BACKENDS))
def test_a_backend_is_named_helped_and_offered_where_it_can_fly(name: str) -> None:
    b = BACKENDS[name]
    assert b.name == name and b.help and callable(b.open_fleet)
    assert (name in launching_backends()) is not b.attaches
    assert (name in study_backends()) is (b.study_fleets is not None)
    assert b.ready_timeout_s > 0 and b.episode_timeout_s > 0


def test_the_kinematic_study_fleets_fly_the_loop_and_the_record_keeps_backend_info(
    metropolis: Scenario, tmp_path: Path
) -> None:
    study_fleets = BACKENDS["kinematic"].study_fleets
    assert study_fleets is not None
    fleets = study_fleets(metropolis, StudySlot("k", 0, tmp_path))
    try:
        with fleets.episode_fleet() as fleet:
            rec = run_episode(metropolis, Variant.NO_GA, 3, fleet).record
            assert rec.backend_info == fleet.record_info() == {}
    finally:
        fleets.close()
    assert rec.completed
