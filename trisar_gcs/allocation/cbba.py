"""CBBA, the consensus-based bundle algorithm (Choi, Brunet and How, 2009), among the search agents.

Each iteration has two phases. Bundle construction: every agent, in turn independent of the
others, adds tasks one at a time while its bundle is shorter than L = ceil(T / A): for each task
not in its bundle it bids its marginal tour cost, the cheapest increase of its tour (tour.py)
over every insertion point of its path, and takes the lowest bid that beats the task's current
winning bid (lower cost wins; ties go to the lower agent index). Consensus: the agents exchange
their winning bids over the communication graph; each task's winner is the lowest bid anyone
holds for it, and an agent outbid on a task releases it and every task it added after it (their
marginal costs were computed on a path that held it). The two phases repeat until no bundle
changes. Insertion costs on a tour do not have the diminishing marginal gain CBBA's convergence
proof needs, so bids are warped (Johnson, Choi, Ponda and How, 2012): an agent never bids less
for a task than for the one it added before, which restores it. Every bid is an agent's own
and is re-sent each round, so on a static connected graph consensus settles within its
diameter of message rounds, and the result does not depend on which connected graph it is;
`generations` counts those rounds.
Deterministic: the generator is not drawn from. Pure numpy.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass

import numpy as np

from trisar_gcs.allocation.base import Allocation
from trisar_gcs.allocation.problem import AllocationProblem
from trisar_gcs.allocation.tour import agent_factor, allocation_from_queues, task_factor

MAX_ITERATIONS = 1000
NO_BID = math.inf


def graph_diameter(adjacency: np.ndarray) -> int:
    """Return the hop diameter of a connected undirected graph (A, A) bool.

    Raises:
        ValueError: if the graph is not connected (consensus could never settle).
    """
    n = adjacency.shape[0]
    reach = np.eye(n, dtype=bool)
    hops = 0
    while not reach.all():
        grown = reach | (reach.astype(int) @ adjacency.astype(int) > 0)
        if np.array_equal(grown, reach):
            raise ValueError("the communication graph is not connected")
        reach, hops = grown, hops + 1
    return hops


def insertion_costs(
    problem: AllocationProblem, agent: int, path: list[int]
) -> tuple[np.ndarray, np.ndarray]:
    """Return, per task, the cheapest increase of agent's tour when it is inserted into path,
    and the insertion index, (T,), (T,)."""
    alpha, kappa = agent_factor(problem), task_factor(problem)
    g = _Agent(problem.agent_pos_enu_m[agent], float(alpha[agent]), kappa, problem.task_pos_enu_m)
    g.path = list(path)
    return g.marginal()


class _Agent:
    """One agent's path (task indices in flying order) and bundle (in the order added)."""

    def __init__(self, start: np.ndarray, alpha: float, kappa: np.ndarray, tasks: np.ndarray):
        self.start, self.alpha, self.kappa, self.tasks = start, alpha, kappa, tasks
        self.path: list[int] = []
        self.bundle: list[int] = []

    def _points(self) -> np.ndarray:
        return np.vstack([self.start[None, :], self.tasks[self.path]])

    def marginal(self) -> tuple[np.ndarray, np.ndarray]:  # see insertion_costs
        """Return, per task, the cheapest insertion cost into the path and where, (T,), (T,)."""
        pts = self._points()  # (k + 1, 3): start, then the path
        k = len(self.path)
        # inserting t after point i (i = 0..k): leg(i, t) + leg(t, i + 1) - leg(i, i + 1)
        to_t = np.sqrt(
            np.vecdot(self.tasks[None, :, :] - pts[:, None, :], self.tasks[None] - pts[:, None])
        )
        cost = to_t * self.kappa[None, :]  # (k + 1, T): arriving at t from point i
        if k:
            nxt = self.path
            from_t = np.sqrt(
                np.vecdot(
                    self.tasks[:, None, :] - self.tasks[None, nxt, :],
                    self.tasks[:, None] - self.tasks[None, nxt],
                )
            )  # (T, k): leaving t for path[i]
            old = np.sqrt(np.vecdot(pts[1:] - pts[:-1], pts[1:] - pts[:-1])) * self.kappa[nxt]
            cost[:k] += from_t.T * self.kappa[nxt][:, None] - old[:, None]
        best = cost.argmin(axis=0)
        return cost[best, np.arange(cost.shape[1])] * self.alpha, best

    def release_from(self, task: int) -> list[int]:
        """Drop task and every task added after it; return the dropped ones."""
        cut = self.bundle.index(task)
        dropped = self.bundle[cut:]
        self.bundle = self.bundle[:cut]
        self.path = [t for t in self.path if t not in dropped]
        return dropped


@dataclass(frozen=True, slots=True)
class CbbaResult:
    """Each agent's path (its queue), bundle (order added), standing bids (A, T), rounds."""

    paths: list[list[int]]
    bundles: list[list[int]]
    bids: np.ndarray
    rounds: int


def cbba_queues(problem: AllocationProblem, adjacency: np.ndarray | None = None) -> CbbaResult:
    """Run CBBA to convergence over the graph (A, A) bool, complete by default.

    Raises:
        ValueError: the graph is not connected.
        RuntimeError: no convergence within MAX_ITERATIONS (not seen with warped bids).
    """
    n_a, n_t = problem.n_agents, problem.n_tasks
    if n_a == 0 or n_t == 0:
        return CbbaResult(
            [[] for _ in range(n_a)], [[] for _ in range(n_a)], np.empty((n_a, n_t)), 0
        )
    graph = np.ones((n_a, n_a), dtype=bool) if adjacency is None else adjacency
    diameter = graph_diameter(graph)
    limit = math.ceil(n_t / n_a)
    alpha, kappa = agent_factor(problem), task_factor(problem)
    agents = [
        _Agent(problem.agent_pos_enu_m[a], float(alpha[a]), kappa, problem.task_pos_enu_m)
        for a in range(n_a)
    ]
    bid = np.full((n_a, n_t), NO_BID)  # each agent's own standing bids
    rounds = 0
    for _ in range(MAX_ITERATIONS):
        winning = bid.min(axis=0)  # what consensus agreed last round
        changed = False
        for a, agent in enumerate(agents):
            while len(agent.bundle) < limit:
                cost, where = agent.marginal()
                # bid warping: never bid less than for an earlier task; choose by true cost
                warped = np.maximum(cost, bid[a, agent.bundle[-1]]) if agent.bundle else cost
                beats = (warped < winning) | ((warped == winning) & (bid.argmin(axis=0) > a))
                beats[agent.bundle] = False
                if not beats.any():
                    break
                t = int(np.flatnonzero(beats)[np.argmin(cost[beats])])
                agent.path.insert(int(where[t]), t)
                agent.bundle.append(t)
                bid[a, t] = warped[t]
                changed = True
        rounds += diameter
        winner = bid.argmin(axis=0)  # lowest bid, lowest agent index on ties
        for a, agent in enumerate(agents):
            lost = [t for t in agent.bundle if winner[t] != a]
            if lost:
                first = min(agent.bundle.index(t) for t in lost)
                for t in agent.release_from(agent.bundle[first]):
                    bid[a, t] = NO_BID
                changed = True
        if not changed:
            return CbbaResult(
                [list(g.path) for g in agents], [list(g.bundle) for g in agents], bid, rounds
            )
    raise RuntimeError(f"CBBA did not converge in {MAX_ITERATIONS} iterations")


class CbbaAllocator:
    """CBBA behind the Allocator interface, over a complete graph unless one is given."""

    name = "cbba"

    def __init__(self, adjacency: np.ndarray | None = None) -> None:
        self.adjacency = adjacency

    def allocate(self, problem: AllocationProblem, rng: np.random.Generator) -> Allocation:
        """Return CBBA's paths, costed as tours (generations = consensus message rounds)."""
        start = time.perf_counter_ns()
        result = cbba_queues(problem, self.adjacency)
        return allocation_from_queues(self.name, problem, result.paths, result.rounds, start)
