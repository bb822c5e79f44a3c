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

from trisar_gcs.allocation.auction import auction_queues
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


# ---- Pinned by hand: bids worked out from the formula in tour.py, auction.py and cbba.py ------


def _on_x(*xs: float) -> np.ndarray:
    return np.array([[x, 0.0, 0.0] for x in xs])


def _line(task_x: tuple[float, float, float] = (10.0, 40.0, 90.0)) -> AllocationProblem:
    """Two agents and three tasks on the x axis, every factor of the tour cost away from 1.

    alpha = beta / v_max: a0 at 0 m (battery 100 %, beta 1) 0.1, a1 at 100 m (50 %, beta 2)
    0.2; kappa = u * tau: t0 (urgency 1, ground) 1.0, t1 (urgency 6, rooftop) 0.5 * 1.25 =
    0.625, t2 (urgency 10, ground) 0.1, at task_x m. A leg's bid is d * alpha * kappa.
    """
    return AllocationProblem(
        ("a0", "a1"),
        _on_x(0.0, 100.0),
        np.array([100.0, 50.0]),
        ("t0", "t1", "t2"),
        _on_x(*task_x),
        np.array([1.0, 6.0, 10.0]),
        np.array([1.0, 1.25, 1.0]),
        10.0,
        CostParams(),
    )


def test_the_auction_s_rounds_worked_out_by_hand() -> None:
    # Tasks at 30, 60, 80 m. Round 1: a0 bids 3.0, 3.75, 0.8; a1 bids 14, 5.0, 0.4: a1 wins t2
    # and moves to 80 m. Round 2: a0 3.0, 3.75; a1 from 80 m 10, 2.5: a1 wins t1 and moves to
    # 60 m. Round 3: t0 costs a0 3.0 and a1 6.0. (Dividing by kappa gives a0 every task,
    # dividing by alpha gives a1 every task, not moving the winner gives a0 t0 and t1.)
    p = _line((30.0, 60.0, 80.0))
    assert auction_queues(p) == [[0], [2, 1]]
    allocation = make_allocator("auction").allocate(p, np.random.default_rng(0))
    assert allocation.assignment == {"a0": ("t0",), "a1": ("t2", "t1")}
    assert allocation.order == ("t0", "t2", "t1")
    assert allocation.cost == pytest.approx(0.4 + 2.5 + 3.0)
    assert allocation.generations == 3


def test_auction_ties_go_to_the_lower_task_then_the_lower_agent() -> None:
    # Every first-round bid is sqrt(125); a0 takes t0, then t1 is 10 m from it and 11.2 m from a1.
    p = AllocationProblem(
        ("a0", "a1"),
        np.array([[-10.0, 0, 0], [10.0, 0, 0]]),
        np.full(2, 100.0),
        ("t0", "t1"),
        np.array([[0.0, 5, 0], [0.0, -5, 0]]),
        np.ones(2),
        np.ones(2),
        15.0,
        CostParams(),
    )
    assert auction_queues(p) == [[0, 1], []]


def test_tour_cost_worked_out_by_hand() -> None:
    p = _line()
    # a0: 0 -> 10 -> 40 (1.0 + 1.875), a1: 100 -> 90 (0.2), and 500 for a task left out.
    assert tour_cost(p, [[0, 1], [2]]) == pytest.approx(3.075)
    assert tour_cost(p, [[1], [2]]) == pytest.approx(2.5 + 0.2 + 500.0)
    orders = np.array([[2, 0, 1], [0, 1, 2]])
    agent_of = np.array([[1, 0, 0], [0, -1, 1]])
    assert population_tour_cost(p, orders, agent_of) == pytest.approx([3.075, 1.0 + 500.0 + 0.2])


def test_cbba_insertion_costs_worked_out_by_hand() -> None:
    p = _line()
    # a0's path [t2] (0 -> 90 m, kappa 0.1): t0 before it 10 + 8 - 9 = 9, after it 80, so
    # 9 * 0.1; t1 before 25 + 5 - 9 = 21, after 31.25, so 2.1; t2 is already there.
    cost, where = insertion_costs(p, 0, [2])
    assert cost == pytest.approx([0.9, 2.1, 0.0])
    assert where.tolist() == [0, 0, 0]
    # a1's path [t2] (100 -> 90 m): t0 after it 80 * 0.2, t1 after it 31.25 * 0.2.
    cost, where = insertion_costs(p, 1, [2])
    assert cost == pytest.approx([16.0, 6.25, 0.0])
    assert where.tolist() == [1, 1, 0]


def test_cbba_s_iterations_worked_out_by_hand() -> None:
    # Iteration 1 (bundles of 2): a0 takes t2 (0.9) then t0 (0.9); a1 takes t2 (0.2) then t1
    # (6.25). Consensus gives t2 to a1, so a0 drops t2 and t0 added after it. Iteration 2: a0
    # takes t0 (1.0) and t1 (1.875, outbidding a1), a1 drops t1. Iteration 3 changes nothing.
    result = cbba_queues(_line())
    assert result.paths == [[0, 1], [2]]
    assert result.bundles == [[0, 1], [2]]
    expected = np.array([[1.0, 1.875, math.inf], [math.inf, math.inf, 0.2]])
    np.testing.assert_allclose(result.bids, expected)
    assert result.rounds == 3
    # On a path graph of two agents the diameter is still one message round.
    line = np.array([[False, True], [True, False]])
    assert cbba_queues(_line(), line).rounds == 3
