"""Greedy = decode of the urgency-sorted order; the allocator factory."""

from __future__ import annotations

import numpy as np
import pytest

from trisar_gcs.allocation import (
    GreedyAllocator,
    cost_matrix,
    decode,
    make_allocator,
    urgency_order,
)
from trisar_gcs.allocation.decode import queues
from trisar_gcs.mission.problem import allocation_problem
from trisar_gcs.mission.scenario import default_scenario_path, load_scenario


def test_urgency_order_is_stable_and_highest_first() -> None:
    assert urgency_order(np.array([5.0, 9.0, 5.0, 10.0, 9.0])).tolist() == [3, 1, 4, 0, 2]


def test_greedy_equals_decode_of_the_urgency_order() -> None:
    s = load_scenario(default_scenario_path())
    for seed in range(5):
        targets = s.jittered_targets(np.random.default_rng(seed))
        problem = allocation_problem(s, targets)
        result = GreedyAllocator().allocate(problem, np.random.default_rng(seed))
        order = urgency_order(problem.urgency)
        costs = cost_matrix(problem)
        agent_of, total = decode(costs, order[None, :], 500.0)
        expected = queues(order, agent_of[0], problem.n_agents)
        assert result.cost == float(total[0])
        assert result.assignment == {
            a: tuple(problem.task_ids[t] for t in tasks)
            for a, tasks in zip(problem.agent_ids, expected, strict=True)
        }
        assert result.order == ("T5", "T1", "T3", "T7", "T4", "T2", "T8", "T6")
        assert result.generations == 0
        assert result.allocator == "greedy"


def test_greedy_ignores_the_generator() -> None:
    problem = allocation_problem(load_scenario(default_scenario_path()))
    a = GreedyAllocator().allocate(problem, np.random.default_rng(1))
    b = GreedyAllocator().allocate(problem, np.random.default_rng(2))
    assert (a.assignment, a.cost) == (b.assignment, b.cost)


def test_ga_is_never_worse_than_greedy_on_the_metropolis() -> None:
    s = load_scenario(default_scenario_path())
    for seed in range(5):
        targets = s.jittered_targets(np.random.default_rng(seed))
        problem = allocation_problem(s, targets)
        ga = make_allocator("ga", s.ga).allocate(problem, np.random.default_rng(seed))
        greedy = make_allocator("greedy", s.ga).allocate(problem, np.random.default_rng(seed))
        assert ga.cost <= greedy.cost + 1e-12


def test_factory() -> None:
    assert make_allocator("ga").name == "ga"
    assert make_allocator("greedy").name == "greedy"
    with pytest.raises(ValueError, match="not one of"):
        make_allocator("aco")
