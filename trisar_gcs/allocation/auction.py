"""Sequential single-item auction: the market-based baseline the paper names as future work.

Each round every unassigned task is bid on by every agent: the tour cost of appending it to the
agent's queue so far, from the end of that queue (tour.py). The lowest bid over all tasks and
agents wins; the task joins that agent's queue, and the next round begins. Ties go to the lower
task, then agent, index. Deterministic: the generator is not drawn from. Pure numpy.
"""

from __future__ import annotations

import time

import numpy as np

from trisar_gcs.allocation.base import Allocation
from trisar_gcs.allocation.problem import AllocationProblem
from trisar_gcs.allocation.tour import agent_factor, allocation_from_queues, task_factor


def auction_queues(problem: AllocationProblem) -> list[list[int]]:
    """Return each agent's queue of task indices, in the order won."""
    alpha, kappa = agent_factor(problem), task_factor(problem)
    tasks = problem.task_pos_enu_m
    at = problem.agent_pos_enu_m.copy()
    open_task = np.ones(problem.n_tasks, dtype=bool)
    queues: list[list[int]] = [[] for _ in range(problem.n_agents)]
    if problem.n_agents == 0:
        return queues
    for _ in range(problem.n_tasks):
        gap = tasks[None, :, :] - at[:, None, :]
        bids = np.sqrt(np.vecdot(gap, gap)) * alpha[:, None] * kappa[None, :]
        bids[:, ~open_task] = np.inf
        # bids.T is (T, A): the first minimum in row-major order is the lowest task, then agent
        task, agent = divmod(int(np.argmin(bids.T.ravel())), problem.n_agents)
        queues[agent].append(task)
        at[agent] = tasks[task]
        open_task[task] = False
    return queues


class AuctionAllocator:
    """The sequential single-item auction behind the Allocator interface."""

    name = "auction"

    def allocate(self, problem: AllocationProblem, rng: np.random.Generator) -> Allocation:
        """Return the auction's queues, costed as tours (generations = rounds)."""
        start = time.perf_counter_ns()
        return allocation_from_queues(
            self.name, problem, auction_queues(problem), problem.n_tasks, start
        )
