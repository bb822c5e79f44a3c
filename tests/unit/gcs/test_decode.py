"""The round-based decoder on hand cases, batched, and its round-table shortcut."""

from __future__ import annotations

import numpy as np
import pytest

from trisar_gcs.allocation.decode import (
    UNASSIGNED,
    RoundTable,
    decode,
    fitness_function,
    queues,
)
from trisar_gcs.allocation.exhaustive import all_orders, optimum

COSTS = np.array([[1.0, 5.0, 2.0], [3.0, 1.0, 4.0]])


def _one(costs: np.ndarray, order: list[int]) -> tuple[list[list[int]], float]:
    agent_of, total = decode(costs, np.array([order]), 500.0)
    return queues(np.array(order), agent_of[0], costs.shape[0]), float(total[0])


def test_round_then_new_round() -> None:
    # task 0 -> agent 0 (1 < 3); task 1 -> agent 1 (agent 0 used this round); new round:
    # task 2 -> agent 0 (2 < 4)
    assert _one(COSTS, [0, 1, 2]) == ([[0, 2], [1]], 4.0)


def test_order_changes_the_assignment() -> None:
    # task 2 -> agent 0 (2); task 0 -> agent 1 (3, agent 0 used); new round: task 1 -> agent 1 (1)
    assert _one(COSTS, [2, 0, 1]) == ([[2], [0, 1]], 6.0)


def test_the_used_agent_is_skipped_even_when_cheaper() -> None:
    costs = np.array([[1.0, 1.0], [10.0, 10.0]])
    assert _one(costs, [0, 1]) == ([[0], [1]], 11.0)


def test_one_agent_takes_everything_in_order() -> None:
    costs = np.array([[3.0, 1.0, 2.0]])
    assert _one(costs, [1, 2, 0]) == ([[1, 2, 0]], 6.0)


def test_ties_go_to_the_lowest_agent_index() -> None:
    assert _one(np.ones((3, 2)), [1, 0]) == ([[1], [0], []], 2.0)


def test_no_agent_leaves_every_task_unassigned() -> None:
    agent_of, total = decode(np.zeros((0, 4)), np.array([[0, 1, 2, 3], [3, 2, 1, 0]]), 500.0)
    assert (agent_of == UNASSIGNED).all()
    assert total.tolist() == [2000.0, 2000.0]
    assert queues(np.arange(4), agent_of[0], 0) == []


def test_batch_equals_one_by_one() -> None:
    rng = np.random.default_rng(0)
    costs = rng.random((3, 7))
    orders = np.argsort(rng.random((50, 7)), axis=1)
    agent_of, total = decode(costs, orders, 500.0)
    for k in range(50):
        one_agent, one_total = decode(costs, orders[k : k + 1], 500.0)
        assert (one_agent[0] == agent_of[k]).all()
        assert one_total[0] == total[k]
        assert total[k] == pytest.approx(costs[agent_of[k], orders[k]].sum())


@pytest.mark.parametrize(("n_agents", "n_tasks"), [(1, 5), (2, 5), (3, 8), (3, 2), (4, 7), (5, 4)])
def test_round_table_equals_decode(n_agents: int, n_tasks: int) -> None:
    rng = np.random.default_rng(n_agents * 10 + n_tasks)
    costs = rng.random((n_agents, n_tasks)) * 10
    orders = np.argsort(rng.random((200, n_tasks)), axis=1)
    assert RoundTable.fits(n_agents, n_tasks)
    table = RoundTable(costs, 500.0)
    np.testing.assert_allclose(table(orders), decode(costs, orders, 500.0)[1], rtol=1e-12)


def test_fitness_function_falls_back_to_decode_when_the_table_is_too_big() -> None:
    assert not RoundTable.fits(5, 20)
    assert not RoundTable.fits(0, 3)
    rng = np.random.default_rng(2)
    costs = rng.random((5, 20))
    orders = np.argsort(rng.random((10, 20)), axis=1)
    evaluate = fitness_function(costs, 500.0)
    assert not isinstance(evaluate, RoundTable)
    np.testing.assert_array_equal(evaluate(orders), decode(costs, orders, 500.0)[1])


def test_all_orders_and_optimum() -> None:
    orders = all_orders(4)
    assert orders.shape == (24, 4)
    assert len({tuple(o) for o in orders.tolist()}) == 24
    best_order, best = optimum(COSTS, 500.0)
    assert best == 4.0  # 1 + 1 + 2: no order does better
    assert _one(COSTS, best_order.tolist())[1] == 4.0
    with pytest.raises(ValueError, match="limited"):
        all_orders(10)
