"""The scaling benchmark's second layout loads every CPU about alike (benchmarks.episode)."""

import pytest

from benchmarks.episode import even_per_process


@pytest.mark.parametrize("cpus", [1, 2, 3, 4])
@pytest.mark.parametrize("most", [1, 3, 20, 40])
@pytest.mark.parametrize("vehicles", [2, 5, 10, 25, 50, 99, 100, 200])
def test_even_per_process_balances_the_pinned_cpus(vehicles: int, most: int, cpus: int) -> None:
    k = even_per_process(vehicles, most, cpus)
    processes = -(-vehicles // k)
    sizes = [min(k, vehicles - p * k) for p in range(processes)]
    loads = [sum(sizes[c::cpus]) for c in range(cpus)]  # the launcher pins p to CPU p mod cpus
    assert 1 <= k <= most
    assert max(loads) - min(loads) < processes  # 20 per process: 50 on two CPUs is 30 / 20


def test_even_per_process_spreads_fifty_over_four_processes() -> None:
    assert even_per_process(50, 20, 2) == 13
    assert even_per_process(200, 20, 2) == 20
    assert even_per_process(5, 20, 2) == 3
