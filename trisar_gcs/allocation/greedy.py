"""The greedy baseline: the GA's decoder applied to one fixed order, urgency highest first."""

from __future__ import annotations

import numpy as np

from trisar_gcs.allocation.base import Allocation, timed_allocation
from trisar_gcs.allocation.problem import AllocationProblem


def urgency_order(urgency: np.ndarray) -> np.ndarray:
    """Return task indices sorted by urgency, highest first; ties keep mission-file order."""
    return np.argsort(-np.asarray(urgency, dtype=float), kind="stable")


class GreedyAllocator:
    """Decode of the urgency-sorted order; ignores the generator (nothing random)."""

    name = "greedy"

    def allocate(self, problem: AllocationProblem, rng: np.random.Generator) -> Allocation:
        """Return the greedy allocation (generations = 0)."""
        order = urgency_order(problem.urgency)
        return timed_allocation(self.name, problem, rng, lambda _costs, _rng: (order, 0))
