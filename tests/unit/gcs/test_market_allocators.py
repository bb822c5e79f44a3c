"""Auction, CBBA and ga-tour against brute force on small instances, and CBBA's convergence.

Brute force enumerates every assignment of the tasks to the agents with every flying order
(a permutation cut into A queues), costed as tours; CBBA's bundles are limited to
ceil(T / A), so it is compared with the optimum under that limit; ga-tour searches priority
orders, so it is compared with the best of every order.
"""

from __future__ import annotations

import itertools
import math

import numpy as np
import pytest

from trisar_gcs.allocation.cbba import CbbaAllocator, cbba_queues, insertion_costs
from trisar_gcs.allocation.decode import decode
from trisar_gcs.allocation.exhaustive import all_orders
from trisar_gcs.allocation.params import CostParams
from trisar_gcs.allocation.problem import AllocationProblem, cost_matrix
from trisar_gcs.allocation.registry import make_allocator
from trisar_gcs.allocation.tour import population_tour_cost, tour_cost


def _problem(seed: int, agents: int | None = None, tasks: int | None = None) -> AllocationProblem:
    rng = np.random.default_rng(seed)
    a = agents or int(rng.integers(2, 4))
    t = tasks or int(rng.integers(3, 7))
    return AllocationProblem(
        tuple(f"a{i}" for i in range(a)),
        rng.uniform(-60, 60, (a, 3)),
        rng.uniform(20, 100, a),
        tuple(f"t{i}" for i in range(t)),
        rng.uniform(-60, 60, (t, 3)),
        rng.integers(1, 11, t).astype(float),
        rng.choice([1.0, 1.25], t),
        15.0,
        CostParams(),
    )


def _clusters(seed: int) -> AllocationProblem:
    """Three agents, each 10 m or less from its own task, the others 200 m away."""
    rng = np.random.default_rng(seed)
    centres = np.array([[0.0, 0, 10], [200, 0, 10], [0, 200, 10]])
    tasks = centres[rng.permutation(3)] + rng.uniform(-5, 5, (3, 3))
    return AllocationProblem(
        ("a0", "a1", "a2"),
        centres + rng.uniform(-3, 3, (3, 3)),
        np.full(3, 100.0),
        tuple(f"t{i}" for i in range(3)),
        tasks,
        rng.integers(1, 11, 3).astype(float),
        np.ones(3),
        15.0,
        CostParams(),
    )


def _brute(p: AllocationProblem, limit: int | None = None) -> float:
    best = math.inf
    for perm in itertools.permutations(range(p.n_tasks)):
        for cuts in itertools.combinations_with_replacement(range(p.n_tasks + 1), p.n_agents - 1):
            edges = [0, *cuts, p.n_tasks]
            queues = [list(perm[edges[i] : edges[i + 1]]) for i in range(p.n_agents)]
            if limit is None or max(map(len, queues)) <= limit:
                best = min(best, tour_cost(p, queues))
    return best


def _cost(name: str, p: AllocationProblem, seed: int = 0) -> float:
    allocation = make_allocator(name).allocate(p, np.random.default_rng(seed))
    index = {t: i for i, t in enumerate(p.task_ids)}
    queues = [[index[t] for t in allocation.assignment[a]] for a in p.agent_ids]
    assert allocation.cost == pytest.approx(tour_cost(p, queues))
    return allocation.cost


@pytest.mark.parametrize("seed", range(4))
def test_auction_and_cbba_find_the_optimum_when_each_agent_has_its_own_cluster(seed: int) -> None:
    p = _clusters(seed)
    best = _brute(p)
    assert _cost("auction", p) == pytest.approx(best)
    assert _cost("cbba", p) == pytest.approx(best)


@pytest.mark.parametrize("seed", range(8))
def test_no_allocator_beats_brute_force(seed: int) -> None:
    p = _problem(seed)
    best, limited = _brute(p), _brute(p, math.ceil(p.n_tasks / p.n_agents))
    assert _cost("auction", p) >= best - 1e-9
    assert _cost("cbba", p) >= limited - 1e-9


def test_ga_tour_finds_the_best_priority_order_by_tour_cost() -> None:
    hits = 0
    for seed in range(8):
        p = _problem(seed, agents=3, tasks=6)
        orders = all_orders(p.n_tasks)
        agent_of = decode(cost_matrix(p), orders, p.cost.unassigned_penalty)[0]
        best = float(population_tour_cost(p, orders, agent_of).min())
        found = _cost("ga-tour", p, seed)
        assert found >= best - 1e-9
        hits += found == pytest.approx(best)
    assert hits >= 7  # a heuristic: on seed 4 it stops short of the best of 720 orders


def _sequential_greedy(p: AllocationProblem) -> list[list[int]]:
    """The centralised sequential greedy assignment CBBA converges to (Choi et al., 2009):
    repeatedly the lowest (warped) marginal bid over every agent with room and free task."""
    limit = math.ceil(p.n_tasks / p.n_agents)
    paths: list[list[int]] = [[] for _ in range(p.n_agents)]
    last = [-math.inf] * p.n_agents
    free = set(range(p.n_tasks))
    while free:
        options = []
        for a in range(p.n_agents):
            if len(paths[a]) < limit:
                cost, where = insertion_costs(p, a, paths[a])
                options += [((max(cost[t], last[a]), cost[t], a, t), int(where[t])) for t in free]
        (bid, _, a, t), where_t = min(options)
        paths[a].insert(where_t, t)
        last[a] = bid
        free.discard(t)
    return paths


@pytest.mark.parametrize("seed", range(20))
def test_cbba_converges_to_the_sequential_greedy_assignment_conflict_free(seed: int) -> None:
    p = _problem(seed + 100, agents=int(2 + seed % 3), tasks=int(3 + seed % 9))
    result = cbba_queues(p)
    flown = sorted(t for path in result.paths for t in path)
    assert flown == list(range(p.n_tasks))  # every task, each by one agent
    assert all(sorted(b) == sorted(q) for b, q in zip(result.bundles, result.paths, strict=True))
    assert result.paths == _sequential_greedy(p)


def test_cbba_s_answer_does_not_depend_on_the_connected_graph_only_its_rounds_do() -> None:
    p = _problem(5, agents=4, tasks=9)
    line = np.eye(4, dtype=bool) | np.eye(4, k=1, dtype=bool) | np.eye(4, k=-1, dtype=bool)
    complete, chain = cbba_queues(p), cbba_queues(p, line)
    assert chain.paths == complete.paths
    assert chain.rounds == 3 * complete.rounds  # the line's diameter is 3, the complete graph's 1
    apart = np.eye(4, dtype=bool)
    with pytest.raises(ValueError, match="not connected"):
        CbbaAllocator(apart).allocate(p, np.random.default_rng(0))
