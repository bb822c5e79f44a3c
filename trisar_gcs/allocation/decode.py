"""The round-based decoder: a priority order of tasks -> per-agent queues and their cost.

Walk the order; give each task to the lowest-cost agent not yet used in the current round; once
every agent has one task in the round, a new round begins (TriSAR paper, GA chromosome). Since
every cost is finite, each step uses exactly one agent, so rounds are the fixed blocks of A
consecutive steps. Vectorised over a population of orders: the loop runs over the T genes, never
over individuals. A task is left unassigned (penalty) only when there is no agent at all.
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np

UNASSIGNED = -1


def decode(
    costs: np.ndarray, orders: np.ndarray, unassigned_penalty: float
) -> tuple[np.ndarray, np.ndarray]:
    """Decode every order of a population at once.

    Args:
        costs: c(a, t), shape (A, T).
        orders: permutations of range(T), shape (P, T).
        unassigned_penalty: added per task that no agent takes.

    Returns:
        agent_of: (P, T) agent index taking the task at each step of the order (-1: none);
        total: (P,) fitness, the sum of the chosen costs plus the penalties.
    """
    n_agents = costs.shape[0]
    n_pop, n_steps = orders.shape
    if n_agents == 0:
        return (
            np.full((n_pop, n_steps), UNASSIGNED, dtype=np.intp),
            np.full(n_pop, unassigned_penalty * n_steps),
        )
    by_task = np.ascontiguousarray(costs.T)
    # Flat cell indices and preallocated buffers: at 200 agents a step's (P, A) arrays are
    # 60 kB, and a temporary per operation cost a fifth of the decode.
    row_starts = np.arange(0, n_pop * n_agents, n_agents)
    chosen_by_step = np.empty((n_steps, n_pop), dtype=np.intp)
    total = np.zeros(n_pop)
    blocked = np.zeros((n_pop, n_agents))
    masked = np.empty((n_pop, n_agents))
    blocked_cells, masked_cells = blocked.ravel(), masked.ravel()
    for j in range(n_steps):
        if j % n_agents == 0:
            blocked.fill(0.0)
        np.add(by_task[orders[:, j]], blocked, out=masked)
        chosen = masked.argmin(axis=1)
        cells = row_starts + chosen
        total += masked_cells[cells]
        blocked_cells[cells] = np.inf
        chosen_by_step[j] = chosen
    return chosen_by_step.T.copy(), total


def queues(order: np.ndarray, agent_of: np.ndarray, n_agents: int) -> list[list[int]]:
    """Return each agent's task indices in decode order, from one order and its agent_of row."""
    out: list[list[int]] = [[] for _ in range(n_agents)]
    for task, agent in zip(order.tolist(), agent_of.tolist(), strict=True):
        if agent != UNASSIGNED:
            out[agent].append(task)
    return out


MAX_TABLE_ROWS = 1 << 14


class RoundTable:
    """Fitness by lookup: the decode's rounds are independent, so precompute every round.

    Each round is the greedy pick of up to A consecutive tasks among all A agents, and its cost
    depends only on those tasks in order. With T tasks padded by a zero-cost dummy (index T) to
    whole rounds, every round is one of (T + 1)^A tuples, decoded once here with ``decode``
    itself; an order's fitness is then the sum of its rounds' table entries. Round codes are
    one integer matrix product (the dummy's share is a constant). Exact up to float summation
    order; used only while the table stays small.
    """

    def __init__(self, costs: np.ndarray, unassigned_penalty: float) -> None:
        n_agents, n_tasks = costs.shape
        rounds = -(-n_tasks // n_agents)
        base = n_tasks + 1
        padded = np.concatenate([costs, np.zeros((n_agents, 1))], axis=1)
        tuples = np.indices((base,) * n_agents).reshape(n_agents, -1).T
        self.table = decode(padded, tuples, unassigned_penalty)[1]
        place = base ** np.arange(n_agents - 1, -1, -1)  # weight of each slot in a round's code
        slots = np.arange(rounds * n_agents)
        weights = np.zeros((rounds * n_agents, rounds), dtype=np.intp)
        weights[slots, slots // n_agents] = place[slots % n_agents]
        self.weights = weights[:n_tasks]
        self.dummy = n_tasks * weights[n_tasks:].sum(axis=0)

    @staticmethod
    def fits(n_agents: int, n_tasks: int) -> bool:
        """Return whether a table for this size is small enough to pay off."""
        return n_agents >= 1 and (n_tasks + 1) ** n_agents <= MAX_TABLE_ROWS

    def __call__(self, orders: np.ndarray) -> np.ndarray:
        """Return the fitness (P,) of orders (P, T)."""
        return self.table[orders @ self.weights + self.dummy].sum(axis=1)


def fitness_function(
    costs: np.ndarray, unassigned_penalty: float
) -> Callable[[np.ndarray], np.ndarray]:
    """Return orders (P, T) -> fitness (P,): the round table when it fits, else ``decode``."""
    n_agents, n_tasks = costs.shape
    if RoundTable.fits(n_agents, n_tasks):
        return RoundTable(costs, unassigned_penalty)
    return lambda orders: decode(costs, orders, unassigned_penalty)[1]
