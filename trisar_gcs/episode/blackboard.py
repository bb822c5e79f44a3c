"""The blackboard of tasks: every target, its queue position, and whether and when it was reached.

A target is reached when any live agent is within reach_3d_m (3-D) or reach_horizontal_m
(horizontal) of it, whichever first (the paper); it is then removed from its agent's queue.
Mutable by design (it evolves with the episode). Pure: numpy only.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass

import numpy as np

from trisar_gcs.mission.scenario import TargetSpec


@dataclass(frozen=True, slots=True)
class Reached:
    """When and by whom a target was reached."""

    step: int
    agent_id: str


class Blackboard:
    """Targets, per-agent queues and reach state of one episode."""

    def __init__(self, targets: Sequence[TargetSpec], agent_ids: Sequence[str]) -> None:
        """Register the episode's (jittered) targets; every queue starts empty."""
        self.targets = tuple(targets)
        self._agent_ids = tuple(agent_ids)
        self._index = {t.target_id: i for i, t in enumerate(self.targets)}
        self._pos = np.array([t.pos_enu_m for t in self.targets], dtype=float).reshape(-1, 3)
        self._open = np.ones(len(self.targets), dtype=bool)
        self._queues: dict[str, list[str]] = {a: [] for a in self._agent_ids}
        self._owner: dict[str, str] = {}
        self.reached: dict[str, Reached] = {}
        # heads() of the last agent ids asked, kept until a queue changes (most steps none does)
        self._heads: tuple[tuple[str, ...], np.ndarray, np.ndarray] | None = None

    @property
    def all_reached(self) -> bool:
        """True when every target has been reached by some agent."""
        return not self._open.any()

    @property
    def reached_count(self) -> int:
        """Number of targets reached so far."""
        return len(self.reached)

    def assign(self, assignment: Mapping[str, Sequence[str]]) -> None:
        """Append each agent's ordered task ids to its queue; unknown ids raise KeyError."""
        for agent, tasks in assignment.items():
            queue = self._queues[agent]
            for task in tasks:
                if task not in self._index:
                    raise KeyError(f"task {task!r} is not on the blackboard")
                if self._open[self._index[task]]:
                    queue.append(task)
                    self._owner[task] = agent
                    self._heads = None

    def queue(self, agent_id: str) -> tuple[str, ...]:
        """Return the agent's queue of unreached tasks, in order."""
        return tuple(self._queues[agent_id])

    def take_queue(self, agent_id: str) -> tuple[str, ...]:
        """Empty the agent's queue (it was lost) and return the unreached tasks it held."""
        tasks = tuple(self._queues[agent_id])
        self._queues[agent_id] = []
        self._heads = None
        for task in tasks:
            del self._owner[task]
        return tasks

    def heads(self, agent_ids: Sequence[str]) -> tuple[np.ndarray, np.ndarray]:
        """Return (target_enu_m (N, 3), has_target (N,)) of each agent's first queued task.

        Fresh arrays every call; they are built once per change of the queues, since the episode
        asks every control step and a fleet of hundreds made the per-agent walk a cost.
        """
        ids = tuple(agent_ids)
        if self._heads is None or self._heads[0] != ids:
            pos = np.zeros((len(ids), 3))
            has = np.zeros(len(ids), dtype=bool)
            for row, agent in enumerate(ids):
                queue = self._queues.get(agent)
                if queue:
                    pos[row] = self._pos[self._index[queue[0]]]
                    has[row] = True
            self._heads = (ids, pos, has)
        return self._heads[1].copy(), self._heads[2].copy()

    def mark_reached(
        self,
        pos_enu_m: np.ndarray,
        alive: np.ndarray,
        step: int,
        reach_3d_m: float,
        reach_horizontal_m: float,
    ) -> tuple[str, ...]:
        """Mark every open target some live agent reaches; return the ids newly reached.

        pos_enu_m is (N, 3) of the agents in `agent_ids` order; the nearest live agent is
        credited. Each reached target leaves its owner's queue.
        """
        open_idx = np.flatnonzero(self._open)
        if open_idx.size == 0 or not alive.any():
            return ()
        # x over all (target, agent) cells, y and z only where x is close enough: dx^2 <= d2_h
        # <= d2 holds in floats too, so no pair that reaches either way is left out, and each
        # distance is computed as over the whole array (same values, same nearest agent)
        r2_3d, r2_h = reach_3d_m**2, reach_horizontal_m**2
        tgt = self._pos[open_idx]
        dx = tgt[:, 0, None] - pos_enu_m[:, 0]
        dx2 = dx * dx
        cells = np.flatnonzero((dx2 <= max(r2_3d, r2_h)) & alive)
        rows, agents = np.divmod(cells, pos_enu_m.shape[0])
        dy = tgt[rows, 1] - pos_enu_m[agents, 1]
        dz = tgt[rows, 2] - pos_enu_m[agents, 2]
        d2_h = dx2.ravel()[cells] + dy * dy
        d2 = d2_h + dz * dz
        hit = (d2 <= r2_3d) | (d2_h <= r2_h)
        if not hit.any():
            return ()
        rows, agents, d2 = rows[hit], agents[hit], d2[hit]
        newly = []
        for row in np.unique(rows):
            t = open_idx[row]
            task = self.targets[t].target_id
            mine = rows == row  # ascending agents: argmin credits the first of equals, as ever
            agent = self._agent_ids[int(agents[mine][np.argmin(d2[mine])])]
            self._open[t] = False
            self.reached[task] = Reached(step, agent)
            owner = self._owner.pop(task, None)
            if owner is not None:
                self._queues[owner].remove(task)
                self._heads = None
            newly.append(task)
        return tuple(newly)
