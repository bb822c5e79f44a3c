"""One allocation instance and the paper's cost function over it.

c(a, t) = d(a, t) / v_max * (1 + (100 - b(a)) / 50) * max(0.1, 11 - u(t)) / 10 * tau(type(t)),
with d the 3-D distance from the agent's position at allocation time (TriSAR paper, task
allocation). Pure numpy.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np

from trisar_gcs.allocation.params import CostParams

if TYPE_CHECKING:
    from trisar_gcs.mission.scenario import Scenario, TargetSpec

BATTERY_FULL_PCT = 100.0
BATTERY_SCALE_PCT = 50.0
URGENCY_CEILING = 11.0
URGENCY_FLOOR_FACTOR = 0.1
URGENCY_SCALE = 10.0


@dataclass(frozen=True, slots=True)
class AllocationProblem:
    """Agents (positions ENU m, shape (A, 3); batteries %, (A,)) and tasks ((T, 3), (T,), (T,))."""

    agent_ids: tuple[str, ...]
    agent_pos_enu_m: np.ndarray
    battery_pct: np.ndarray
    task_ids: tuple[str, ...]
    task_pos_enu_m: np.ndarray
    urgency: np.ndarray
    type_factor: np.ndarray
    v_max_m_s: float
    cost: CostParams

    def __post_init__(self) -> None:
        a, t = len(self.agent_ids), len(self.task_ids)
        shapes = {
            "agent_pos_enu_m": (self.agent_pos_enu_m, (a, 3)),
            "battery_pct": (self.battery_pct, (a,)),
            "task_pos_enu_m": (self.task_pos_enu_m, (t, 3)),
            "urgency": (self.urgency, (t,)),
            "type_factor": (self.type_factor, (t,)),
        }
        for name, (array, shape) in shapes.items():
            if np.shape(array) != shape:
                raise ValueError(f"{name} has shape {np.shape(array)}, expected {shape}")
            if not np.all(np.isfinite(array)):
                raise ValueError(f"{name} is not finite")
        if not np.all((self.battery_pct >= 0) & (self.battery_pct <= BATTERY_FULL_PCT)):
            raise ValueError(f"battery_pct = {self.battery_pct} is outside [0, 100]")
        if not self.v_max_m_s > 0:
            raise ValueError(f"v_max_m_s = {self.v_max_m_s} must be > 0")

    @property
    def n_agents(self) -> int:
        """Number of agents A."""
        return len(self.agent_ids)

    @property
    def n_tasks(self) -> int:
        """Number of tasks T."""
        return len(self.task_ids)

    @classmethod
    def from_scenario(
        cls,
        scenario: Scenario,
        targets: Sequence[TargetSpec] | None = None,
        agent_pos_enu_m: np.ndarray | None = None,
        battery_pct: np.ndarray | None = None,
        agent_ids: Sequence[str] | None = None,
    ) -> AllocationProblem:
        """Build a problem from a scenario.

        Args:
            scenario: gives v_max, the cost parameters and the defaults below.
            targets: the tasks (e.g. the episode's jittered targets, or the unreached ones);
                default the scenario's targets as written.
            agent_pos_enu_m: (A, 3) positions aligned with agent_ids; default their spawns.
            battery_pct: (A,) batteries; default 100 each.
            agent_ids: the agents to allocate (e.g. the search agents still alive); default the
                scenario's search agents.
        """
        from trisar_gcs.mission.scenario import TargetType

        ids = (
            tuple(agent_ids)
            if agent_ids is not None
            else tuple(a.agent_id for a in scenario.search_agents())
        )
        if agent_pos_enu_m is None:
            agent_pos_enu_m = np.array(
                [scenario.agents[scenario.agent_index(i)].spawn_enu_m for i in ids], dtype=float
            ).reshape(len(ids), 3)
        if battery_pct is None:
            battery_pct = np.full(len(ids), BATTERY_FULL_PCT)
        tasks = tuple(targets) if targets is not None else scenario.targets
        factor = {
            TargetType.ROOFTOP: scenario.cost.rooftop_factor,
            TargetType.GROUND: scenario.cost.ground_factor,
        }
        return cls(
            agent_ids=ids,
            agent_pos_enu_m=np.asarray(agent_pos_enu_m, dtype=float),
            battery_pct=np.asarray(battery_pct, dtype=float),
            task_ids=tuple(t.target_id for t in tasks),
            task_pos_enu_m=np.array([t.pos_enu_m for t in tasks], dtype=float).reshape(-1, 3),
            urgency=np.array([t.urgency for t in tasks], dtype=float),
            type_factor=np.array([factor[t.target_type] for t in tasks], dtype=float),
            v_max_m_s=scenario.thresholds.v_max_m_s,
            cost=scenario.cost,
        )


def cost_matrix(problem: AllocationProblem) -> np.ndarray:
    """Return c(a, t) for every agent and task, shape (A, T), in seconds-like cost units."""
    d_m = np.linalg.norm(
        problem.agent_pos_enu_m[:, None, :] - problem.task_pos_enu_m[None, :, :], axis=2
    )
    battery = 1.0 + (BATTERY_FULL_PCT - problem.battery_pct) / BATTERY_SCALE_PCT
    urgency = np.maximum(URGENCY_FLOOR_FACTOR, URGENCY_CEILING - problem.urgency) / URGENCY_SCALE
    return d_m / problem.v_max_m_s * battery[:, None] * (urgency * problem.type_factor)[None, :]
