"""ga-tour: the paper's GA, but its fitness is the tour cost, travel from task to task included.

Same chromosome, decoder and operators as the paper's GA (ga.py); only the fitness differs: the
decoded queues are flown in order from each agent's position (tour.py), where the paper sums
each task's cost from the agent's position at allocation time, as if every task were flown from
there. Pure numpy.
"""

from __future__ import annotations

import time

import numpy as np

from trisar_gcs.allocation.base import Allocation
from trisar_gcs.allocation.decode import decode, queues
from trisar_gcs.allocation.ga import evolve
from trisar_gcs.allocation.params import GaParams
from trisar_gcs.allocation.problem import AllocationProblem, cost_matrix
from trisar_gcs.allocation.tour import allocation_from_queues, population_tour_cost


class GaTourAllocator:
    """The GA over priority orders with the tour cost as fitness."""

    name = "ga-tour"

    def __init__(self, params: GaParams | None = None) -> None:
        self.params = params if params is not None else GaParams()

    def allocate(self, problem: AllocationProblem, rng: np.random.Generator) -> Allocation:
        """Return the best order's queues, costed as tours, with the generations run."""
        start = time.perf_counter_ns()
        costs = cost_matrix(problem)
        penalty = problem.cost.unassigned_penalty

        def fitness(orders: np.ndarray) -> np.ndarray:
            return population_tour_cost(problem, orders, decode(costs, orders, penalty)[0])

        order, generations = evolve(costs, self.params, penalty, rng, fitness)
        agent_of = decode(costs, order[None, :], penalty)[0][0]
        return allocation_from_queues(
            self.name, problem, queues(order, agent_of, problem.n_agents), generations, start
        )
