"""Brute force over every priority order: the decoder's true optimum, for tests and benchmarks.

T! orders (40,320 for the paper's 8 tasks), decoded in chunks with the same vectorised decoder.
"""

from __future__ import annotations

import itertools
import math

import numpy as np

from trisar_gcs.allocation.decode import decode

MAX_TASKS = 9
CHUNK = 65536


def all_orders(n_tasks: int) -> np.ndarray:
    """Return every permutation of range(n_tasks), shape (n_tasks!, n_tasks)."""
    if n_tasks > MAX_TASKS:
        raise ValueError(f"{n_tasks} tasks: brute force is limited to {MAX_TASKS}")
    flat = np.fromiter(
        itertools.chain.from_iterable(itertools.permutations(range(n_tasks))),
        dtype=np.intp,
        count=math.factorial(n_tasks) * n_tasks,
    )
    return flat.reshape(-1, n_tasks)


def optimum(
    costs: np.ndarray, unassigned_penalty: float, orders: np.ndarray | None = None
) -> tuple[np.ndarray, float]:
    """Return the best order and its cost over every order (or the ``orders`` given)."""
    orders = all_orders(costs.shape[1]) if orders is None else orders
    best_cost, best_order = math.inf, orders[0]
    for start in range(0, orders.shape[0], CHUNK):
        chunk = orders[start : start + CHUNK]
        total = decode(costs, chunk, unassigned_penalty)[1]
        i = int(total.argmin())
        if total[i] < best_cost:
            best_cost, best_order = float(total[i]), chunk[i]
    return best_order, best_cost
