"""The tour cost: each agent's queue flown in order from its position, travel between tasks counted.

tour(a, q) = sum over the queue q = (t_1, ..., t_k) of d(x_(i-1), t_i) / v_max * beta(a) * u(t_i)
* tau(t_i), with x_0 the agent's position and x_i task t_i's; beta(a) = 1 + (100 - b(a)) / 50,
u(t) = max(0.1, 11 - urgency) / 10 and tau the type factor, as in the paper's c(a, t), which is
the first term alone. Shared by the auction, CBBA and ga-tour, so they minimise one objective.
Pure numpy.
"""

from __future__ import annotations

import time
from collections.abc import Sequence

import numpy as np

from trisar_gcs.allocation.base import NS_PER_MS, Allocation
from trisar_gcs.allocation.decode import UNASSIGNED
from trisar_gcs.allocation.problem import (
    BATTERY_FULL_PCT,
    BATTERY_SCALE_PCT,
    URGENCY_CEILING,
    URGENCY_FLOOR_FACTOR,
    URGENCY_SCALE,
    AllocationProblem,
)


def agent_factor(problem: AllocationProblem) -> np.ndarray:
    """Return beta(a) / v_max per agent, shape (A,)."""
    battery = 1.0 + (BATTERY_FULL_PCT - problem.battery_pct) / BATTERY_SCALE_PCT
    return battery / problem.v_max_m_s


def task_factor(problem: AllocationProblem) -> np.ndarray:
    """Return u(t) * tau(t) per task, shape (T,)."""
    urgency = np.maximum(URGENCY_FLOOR_FACTOR, URGENCY_CEILING - problem.urgency) / URGENCY_SCALE
    return urgency * problem.type_factor


def tour_cost(problem: AllocationProblem, queues: Sequence[Sequence[int]]) -> float:
    """Return the summed tour cost of every agent's queue of task indices, plus the penalty
    for each task in no queue."""
    alpha, kappa = agent_factor(problem), task_factor(problem)
    total, seen = 0.0, 0
    for a, queue in enumerate(queues):
        at = problem.agent_pos_enu_m[a]
        for t in queue:
            x = problem.task_pos_enu_m[t]
            total += float(np.linalg.norm(x - at)) * alpha[a] * kappa[t]
            at, seen = x, seen + 1
    return total + problem.cost.unassigned_penalty * (problem.n_tasks - seen)


def population_tour_cost(
    problem: AllocationProblem, orders: np.ndarray, agent_of: np.ndarray
) -> np.ndarray:
    """Return the tour cost (P,) of decoded orders (P, T) with their agents agent_of (P, T).

    Each agent's queue is its tasks in decode order (as the decoder's queues); vectorised over
    the population, one pass over the T genes.
    """
    n_pop, n_tasks = orders.shape
    if problem.n_agents == 0:  # every task unassigned: nobody to fly a leg from
        return np.full(n_pop, problem.cost.unassigned_penalty * n_tasks)
    alpha, kappa = agent_factor(problem), task_factor(problem)
    rows = np.arange(n_pop)
    at = np.broadcast_to(problem.agent_pos_enu_m, (n_pop, problem.n_agents, 3)).copy()
    total = np.zeros(n_pop)
    for j in range(n_tasks):
        t, a = orders[:, j], agent_of[:, j]
        missing = a == UNASSIGNED
        a_safe = np.where(missing, 0, a)
        x = problem.task_pos_enu_m[t]
        leg = np.sqrt(np.vecdot(x - at[rows, a_safe], x - at[rows, a_safe]))
        total += np.where(missing, problem.cost.unassigned_penalty, leg * alpha[a_safe] * kappa[t])
        at[rows[~missing], a_safe[~missing]] = x[~missing]
    return total


def allocation_from_queues(
    name: str,
    problem: AllocationProblem,
    queues: Sequence[Sequence[int]],
    generations: int,
    start_ns: int,
) -> Allocation:
    """Return the Allocation of these queues (task indices), costed as a tour, timed from
    start_ns (a perf_counter_ns reading)."""
    cost = tour_cost(problem, queues)
    return Allocation(
        allocator=name,
        assignment={
            agent_id: tuple(problem.task_ids[t] for t in queue)
            for agent_id, queue in zip(problem.agent_ids, queues, strict=True)
        },
        cost=cost,
        generations=generations,
        time_ms=(time.perf_counter_ns() - start_ns) / NS_PER_MS,
        order=tuple(problem.task_ids[t] for queue in queues for t in queue),
    )
