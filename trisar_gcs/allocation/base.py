"""The allocator interface and its result, shared by the GA and the greedy baseline."""

from __future__ import annotations

import time
from collections.abc import Callable
from dataclasses import dataclass
from typing import Protocol

import numpy as np

from trisar_gcs.allocation.decode import decode, queues
from trisar_gcs.allocation.problem import AllocationProblem, cost_matrix

NS_PER_MS = 1e6


@dataclass(frozen=True, slots=True)
class Allocation:
    """An allocator's answer: each agent's ordered task ids, their total cost, effort and time.

    ``assignment`` holds every agent of the problem (an empty tuple for an idle one);
    ``generations`` is 0 for allocators that do not iterate; ``time_ms`` is wall time.
    """

    allocator: str
    assignment: dict[str, tuple[str, ...]]
    cost: float
    generations: int
    time_ms: float
    order: tuple[str, ...] = ()


class Allocator(Protocol):
    """Anything that turns a problem into an Allocation, seeded by the generator it is given."""

    name: str

    def allocate(self, problem: AllocationProblem, rng: np.random.Generator) -> Allocation:
        """Return the allocation for this problem."""
        ...


SearchFn = Callable[[np.ndarray, np.random.Generator], tuple[np.ndarray, int]]


def timed_allocation(
    name: str, problem: AllocationProblem, rng: np.random.Generator, search: SearchFn
) -> Allocation:
    """Run ``search(costs, rng) -> (order, generations)`` and decode its order into a result.

    The wall time covers the cost matrix, the search and the decode, as the paper timed it.
    """
    start_ns = time.perf_counter_ns()
    costs = cost_matrix(problem)
    order, generations = search(costs, rng)
    agent_of, total = decode(costs, order[None, :], problem.cost.unassigned_penalty)
    per_agent = queues(order, agent_of[0], problem.n_agents)
    elapsed_ms = (time.perf_counter_ns() - start_ns) / NS_PER_MS
    return Allocation(
        allocator=name,
        assignment={
            agent_id: tuple(problem.task_ids[t] for t in tasks)
            for agent_id, tasks in zip(problem.agent_ids, per_agent, strict=True)
        },
        cost=float(total[0]),
        generations=generations,
        time_ms=elapsed_ms,
        order=tuple(problem.task_ids[t] for t in order.tolist()),
    )
