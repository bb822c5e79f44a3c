"""Task allocation: the paper's cost function, the GA and the greedy baseline behind one interface.

Pure and seeded: imports no socket, zenoh, jsbsim, pymavlink or clock except perf_counter for the
reported wall time.
"""

from __future__ import annotations

from trisar_gcs.allocation.base import Allocation, Allocator
from trisar_gcs.allocation.decode import decode
from trisar_gcs.allocation.ga import GaAllocator
from trisar_gcs.allocation.greedy import GreedyAllocator, urgency_order
from trisar_gcs.allocation.params import CostParams, GaParams
from trisar_gcs.allocation.problem import AllocationProblem, cost_matrix

ALLOCATORS = ("ga", "greedy")


def make_allocator(name: str, ga: GaParams | None = None) -> Allocator:
    """Return the allocator called ``name`` ("ga" or "greedy"); ``ga`` configures the GA.

    Raises:
        ValueError: for an unknown name.
    """
    if name == "ga":
        return GaAllocator(ga)
    if name == "greedy":
        return GreedyAllocator()
    raise ValueError(f"allocator {name!r} is not one of {', '.join(ALLOCATORS)}")


__all__ = [
    "ALLOCATORS",
    "Allocation",
    "AllocationProblem",
    "Allocator",
    "CostParams",
    "GaAllocator",
    "GaParams",
    "GreedyAllocator",
    "cost_matrix",
    "decode",
    "make_allocator",
    "urgency_order",
]
