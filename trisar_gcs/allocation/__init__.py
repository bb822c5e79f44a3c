"""Task allocation: the paper's cost function, the allocators behind one interface
and one registry (`registry.py`, which says how to add one).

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
from trisar_gcs.allocation.registry import ALLOCATORS, AllocatorEntry, make_allocator

__all__ = [
    "ALLOCATORS",
    "Allocation",
    "AllocationProblem",
    "Allocator",
    "AllocatorEntry",
    "CostParams",
    "GaAllocator",
    "GaParams",
    "GreedyAllocator",
    "cost_matrix",
    "decode",
    "make_allocator",
    "urgency_order",
]
