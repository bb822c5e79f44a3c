"""Every allocator the episode loop can fly, by name.

An allocator turns a problem (agents' positions and batteries, targets, cost parameters) into
an Allocation: each agent's ordered target ids (an empty tuple for an idle one), the total
cost, its effort (generations) and wall time::

    allocate(problem: AllocationProblem, rng: np.random.Generator) -> Allocation

Draw only from `rng` (the episode's generator), so a seed fixes the result. Every agent of the
problem appears in the assignment, and every target at most once.

To add one: write a pure module in `trisar_gcs/allocation/` (numpy, no sockets; add it to
GCS_CORES in tests/unit/gcs/test_layering.py) with a class satisfying `base.Allocator`
(`timed_allocation` times and decodes a priority order for you), and add one
`AllocatorEntry(name, help, build)` line to `ALLOCATORS` below; `build` receives the
scenario's parameters. The name becomes a choice of `trisar allocate --allocator` and a
variant's allocator (`trisar run --variant NAME+repulsion`), and the contract test
(tests/unit/gcs/test_registries.py) checks it with every other.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

from trisar_gcs.allocation.auction import AuctionAllocator
from trisar_gcs.allocation.base import Allocator
from trisar_gcs.allocation.cbba import CbbaAllocator
from trisar_gcs.allocation.ga import GaAllocator
from trisar_gcs.allocation.ga_tour import GaTourAllocator
from trisar_gcs.allocation.greedy import GreedyAllocator
from trisar_gcs.allocation.params import GaParams


@dataclass(frozen=True, slots=True)
class AllocatorEntry:
    """A registered allocator: its name (CLI and record spelling), one-line help, factory."""

    name: str
    help: str
    build: Callable[[GaParams], Allocator]


ALLOCATORS: dict[str, AllocatorEntry] = {
    a.name: a
    for a in (
        AllocatorEntry("ga", "the paper's genetic algorithm over priority orders", GaAllocator),
        AllocatorEntry(
            "greedy", "the GA's decoder on the urgency order", lambda _ga: GreedyAllocator()
        ),
        AllocatorEntry(
            "ga-tour",
            "the GA with the tour cost (travel between tasks) as fitness",
            GaTourAllocator,
        ),
        AllocatorEntry(
            "auction",
            "sequential single-item auction on the tour cost",
            lambda _ga: AuctionAllocator(),
        ),
        AllocatorEntry(
            "cbba",
            "consensus-based bundle algorithm among the search agents (complete graph)",
            lambda _ga: CbbaAllocator(),
        ),
    )
}


def make_allocator(name: str, ga: GaParams | None = None) -> Allocator:
    """Return the allocator called `name`, built with the scenario's GA parameters `ga`.

    Raises:
        ValueError: for an unknown name, listing the known ones.
    """
    try:
        entry = ALLOCATORS[name]
    except KeyError:
        raise ValueError(
            f"allocator {name!r} is not one of {', '.join(sorted(ALLOCATORS))}"
        ) from None
    return entry.build(ga if ga is not None else GaParams())
