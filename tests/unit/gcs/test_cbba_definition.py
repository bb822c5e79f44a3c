"""CBBA at its edges, worked out by hand from its definition (trisar_gcs/allocation/cbba.py).

Bids are marginal tour costs d * alpha * kappa; with a full battery and v_max = 10 m/s alpha is
0.1, with urgency 1 on the ground kappa is 1, so a bid is a tenth of the distance. Bundles hold
ceil(T / A) tasks, ties go to the lower agent index, and each iteration (bundles, then
consensus) costs the graph's diameter in message rounds, the last one, which changes nothing,
included.
"""

from __future__ import annotations

import numpy as np
import pytest

from trisar_gcs.allocation import cbba
from trisar_gcs.allocation.cbba import CbbaAllocator, cbba_queues
from trisar_gcs.allocation.params import CostParams
from trisar_gcs.allocation.problem import AllocationProblem


def _problem(
    agents: list[tuple[float, float]], tasks: list[tuple[float, float]]
) -> AllocationProblem:
    return AllocationProblem(
        tuple(f"a{i}" for i in range(len(agents))),
        np.array([(x, y, 0.0) for x, y in agents]).reshape(-1, 3),
        np.full(len(agents), 100.0),
        tuple(f"t{i}" for i in range(len(tasks))),
        np.array([(x, y, 0.0) for x, y in tasks]).reshape(-1, 3),
        np.ones(len(tasks)),
        np.ones(len(tasks)),
        10.0,
        CostParams(),
    )


@pytest.mark.parametrize(("agents", "tasks"), [(0, 3), (2, 0), (0, 0)])
def test_no_agents_or_no_tasks_give_empty_paths_and_no_rounds(agents: int, tasks: int) -> None:
    p = _problem([(10.0 * a, 0.0) for a in range(agents)], [(5.0, t) for t in range(tasks)])
    result = cbba_queues(p)
    assert result.paths == [[] for _ in range(agents)]
    assert result.bundles == [[] for _ in range(agents)]
    assert result.bids.shape == (agents, tasks) and result.rounds == 0


def test_a_single_agent_takes_every_task_in_the_cheapest_insertion_order() -> None:
    # Tasks at 30, 10 and 20 m on its line: bids 1.0 (t1), then t2 after it 1.0, then t0 after
    # them 1.0: the path is flown outwards. Alone it sends no messages: no rounds.
    result = cbba_queues(_problem([(0.0, 0.0)], [(30.0, 0.0), (10.0, 0.0), (20.0, 0.0)]))
    assert result.paths == [[1, 2, 0]] and result.bundles == [[1, 2, 0]]
    np.testing.assert_allclose(result.bids, [[1.0, 1.0, 1.0]])
    assert result.rounds == 0


def test_a_single_task_goes_to_the_cheaper_agent() -> None:
    # a0 is 30 m from it, a1 20 m: both bid in iteration 1, consensus gives it to a1 (2.0),
    # a0 releases it; iteration 2 changes nothing.
    result = cbba_queues(_problem([(-30.0, 0.0), (20.0, 0.0)], [(0.0, 0.0)]))
    assert result.paths == [[], [0]]
    np.testing.assert_allclose(result.bids, [[np.inf], [2.0]])
    assert result.rounds == 2


def test_an_exact_tie_goes_to_the_lower_agent_and_the_loser_bids_elsewhere() -> None:
    # Bundles of 1. a1 and a2 stand together at the origin, a0 at (-20, 0). t0 at (10, 10) is
    # 14.1 m from a1 and a2 (a tie: a1 takes it); a2's best left is t2 at (0, 20), 20 m (against
    # 22.4 m for t1); a0 takes t1 at (-10, 20), 22.4 m (against 28.3 m for t2).
    p = _problem([(-20.0, 0.0), (0.0, 0.0), (0.0, 0.0)], [(10.0, 10.0), (-10.0, 20.0), (0.0, 20.0)])
    assert cbba_queues(p).paths == [[1], [0], [2]]


def test_ties_on_the_first_and_second_tasks_settle() -> None:
    # Bundles of 2. a0 at (20, -10) is 10 m from t2 at (20, 0); a1 and a2 at (10, 20) are 10 m
    # from t3 at (0, 20): equal bids of 1.0, a0 takes t2 and a1 (before a2) t3. Then t1 at
    # (0, 10) costs a1 10 m after t3 (1.0) against 14.1 m for a2 and 22.4 m for a0 after t2;
    # t0 at (-10, 10) is left to a2, 22.4 m, against 31.6 m after t2 for a0.
    p = _problem(
        [(20.0, -10.0), (10.0, 20.0), (10.0, 20.0)],
        [(-10.0, 10.0), (0.0, 10.0), (20.0, 0.0), (0.0, 20.0)],
    )
    assert cbba_queues(p).paths == [[2], [3, 1], [0]]


def test_a_disconnected_graph_is_refused_by_name() -> None:
    p = _problem([(0.0, 0.0), (10.0, 0.0)], [(5.0, 0.0)])
    with pytest.raises(ValueError, match=r"^the communication graph is not connected$"):
        CbbaAllocator(np.eye(2, dtype=bool)).allocate(p, np.random.default_rng(0))


def test_no_convergence_within_the_iteration_cap_is_an_error(
    monkeypatch: pytest.MonkeyPatch,
) -> None:
    monkeypatch.setattr(cbba, "MAX_ITERATIONS", 1)  # the single-task case needs two
    p = _problem([(-30.0, 0.0), (20.0, 0.0)], [(0.0, 0.0)])
    with pytest.raises(RuntimeError, match=r"^CBBA did not converge in 1 iterations$"):
        cbba_queues(p)
