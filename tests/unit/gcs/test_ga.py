"""The GA: brute-force optimum on the metropolis, seeded determinism, and each operator."""

from __future__ import annotations

import numpy as np
import pytest

from trisar_gcs.allocation import AllocationProblem, GaAllocator, GaParams, cost_matrix
from trisar_gcs.allocation.exhaustive import all_orders, optimum
from trisar_gcs.allocation.ga import (
    _pmx_children,
    _segment_masks,
    evolve,
    pmx,
    swap_mutation,
    tournament,
)
from trisar_gcs.mission.problem import allocation_problem
from trisar_gcs.mission.scenario import Scenario, default_scenario_path, load_scenario


@pytest.fixture(scope="module")
def metropolis() -> Scenario:
    return load_scenario(default_scenario_path())


def _problem(s: Scenario, seed: int) -> AllocationProblem:
    return allocation_problem(s, s.jittered_targets(np.random.default_rng(seed)))


def test_reaches_the_brute_force_optimum_of_the_metropolis(metropolis: Scenario) -> None:
    orders = all_orders(8)
    for seed in range(6):
        problem = _problem(metropolis, seed)
        _, best = optimum(cost_matrix(problem), problem.cost.unassigned_penalty, orders)
        result = GaAllocator(metropolis.ga).allocate(problem, np.random.default_rng(seed))
        assert result.cost == pytest.approx(best, rel=1e-12), f"seed {seed}"


def test_same_seed_same_result(metropolis: Scenario) -> None:
    problem = _problem(metropolis, 11)
    a = GaAllocator(metropolis.ga).allocate(problem, np.random.default_rng(5))
    b = GaAllocator(metropolis.ga).allocate(problem, np.random.default_rng(5))
    assert (a.assignment, a.cost, a.generations, a.order) == (
        b.assignment,
        b.cost,
        b.generations,
        b.order,
    )
    budget = GaParams(max_generations=3)
    runs = {GaAllocator(budget).allocate(problem, np.random.default_rng(s)).order for s in range(6)}
    assert len(runs) > 1  # the seed matters


def test_result_shape_and_budget(metropolis: Scenario) -> None:
    problem = _problem(metropolis, 0)
    result = GaAllocator(metropolis.ga).allocate(problem, np.random.default_rng(0))
    assert result.allocator == "ga"
    assert set(result.assignment) == set(problem.agent_ids)
    assigned = [t for tasks in result.assignment.values() for t in tasks]
    assert sorted(assigned) == sorted(problem.task_ids)
    assert sorted(result.order) == sorted(problem.task_ids)
    assert metropolis.ga.stall_generations <= result.generations <= metropolis.ga.max_generations
    assert result.time_ms > 0


def test_generation_limits_are_honoured() -> None:
    rng = np.random.default_rng(0)
    costs = rng.random((3, 8))
    _, gens = evolve(costs, GaParams(max_generations=0), 500.0, rng)
    assert gens == 0
    _, gens = evolve(costs, GaParams(stall_generations=1, max_generations=100), 500.0, rng)
    assert 1 <= gens < 100
    _, gens = evolve(costs, GaParams(stall_generations=100, max_generations=7), 500.0, rng)
    assert gens == 7


def test_trivial_sizes() -> None:
    rng = np.random.default_rng(0)
    assert evolve(np.ones((2, 0)), GaParams(), 500.0, rng)[0].tolist() == []
    assert evolve(np.ones((2, 1)), GaParams(), 500.0, rng)[0].tolist() == [0]


def test_pmx_textbook_example() -> None:
    # Goldberg's example, 0-based: segment [3, 7) from the second parent, collisions mapped
    keep = np.array([[0, 1, 2, 3, 4, 5, 6, 7, 8]])
    give = np.array([[3, 4, 1, 0, 7, 6, 5, 8, 2]])
    segment = np.zeros((1, 9), dtype=bool)
    segment[0, 3:7] = True
    child = _pmx_children(keep, give, segment)
    assert child.tolist() == [[3, 1, 2, 0, 7, 6, 5, 4, 8]]


def _pmx_reference(keep: list[int], give: list[int], lo: int, hi: int) -> list[int]:
    mapping = {give[k]: keep[k] for k in range(lo, hi)}
    child = []
    for j, gene in enumerate(keep):
        if lo <= j < hi:
            child.append(give[j])
            continue
        value = gene
        while value in mapping:
            value = mapping[value]
        child.append(value)
    return child


def test_pmx_equals_the_reference_on_random_pairs() -> None:
    rng = np.random.default_rng(1)
    for n in (2, 5, 8, 13):
        first = np.argsort(rng.random((60, n)), axis=1)
        second = np.argsort(rng.random((60, n)), axis=1)
        lo = rng.integers(0, n, 60)
        hi = rng.integers(lo, n + 1)
        genes = np.arange(n)
        segment = (genes >= lo[:, None]) & (genes < hi[:, None])
        children = _pmx_children(first, second, segment)
        for k in range(60):
            assert children[k].tolist() == _pmx_reference(
                first[k].tolist(), second[k].tolist(), int(lo[k]), int(hi[k])
            )


def test_pmx_probability() -> None:
    rng = np.random.default_rng(3)
    first = np.argsort(rng.random((200, 8)), axis=1)
    second = np.argsort(rng.random((200, 8)), axis=1)
    a, b = pmx(first, second, 0.0, rng)
    assert (a == first).all() and (b == second).all()
    a, b = pmx(first, second, 1.0, rng)
    for child in np.concatenate([a, b]):
        assert sorted(child.tolist()) == list(range(8))
    changed = (a != first).any(axis=1).mean()
    assert changed > 0.6


def test_swap_mutation_matches_sequential_swaps() -> None:
    population = np.argsort(np.random.default_rng(4).random((30, 8)), axis=1)
    mutated = population.copy()
    swap_mutation(mutated, 0.15, np.random.default_rng(9))
    rng = np.random.default_rng(9)  # the same draws, applied one by one
    hits = rng.random((30, 8)) < 0.15
    draws = iter(rng.random(int(hits.sum())))
    expected = population.copy()
    for r in range(30):
        for i in range(8):
            if hits[r, i]:
                j = int(next(draws) * 7)
                j += j >= i
                expected[r, i], expected[r, j] = expected[r, j], expected[r, i]
    assert (mutated == expected).all()
    assert (mutated != population).any()
    for row in mutated:
        assert sorted(row.tolist()) == list(range(8))


def test_swap_mutation_extremes() -> None:
    population = np.argsort(np.random.default_rng(4).random((30, 8)), axis=1)
    untouched = population.copy()
    swap_mutation(untouched, 0.0, np.random.default_rng(0))
    assert (untouched == population).all()
    view = population.T.copy().T  # a non-contiguous array is mutated in place too
    swap_mutation(view, 1.0, np.random.default_rng(0))
    assert (view != population).any()


def test_tournament_prefers_the_fit() -> None:
    rng = np.random.default_rng(0)
    fitness = np.arange(40, dtype=float)
    winners = tournament(fitness, 4000, 3, rng)
    # E[min of 3 uniform ranks] is about 9.5 of 39; uniform picks average 19.5
    assert winners.mean() < 12
    assert (tournament(fitness, 50, 1, rng) >= 0).all()
    assert set(tournament(fitness, 4000, 3, rng).tolist()) - set(range(40)) == set()


def test_cut_points_follow_deaps_rule() -> None:
    n = 6
    masks = _segment_masks(n)
    assert not masks[:, n].any()  # the column of pairs that do not cross
    for c1 in range(n + 1):
        for c2 in range(n):
            lo, hi = (c1, c2 + 1) if c2 >= c1 else (c2, c1)
            assert masks[c1, c2].tolist() == [lo <= g < hi for g in range(n)]
