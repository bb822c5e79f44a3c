"""One allocation instance and the paper's cost function over it.

c(a, t) = d(a, t) / v_max * (1 + (100 - b(a)) / 50) * max(0.1, 11 - u(t)) / 10 * tau(type(t)),
with d the 3-D distance from the agent's position at allocation time (TriSAR paper, task
allocation). Pure numpy; knows nothing of scenarios (mission/problem.py builds one from a
scenario).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from trisar_gcs.allocation.params import CostParams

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


def cost_matrix(problem: AllocationProblem) -> np.ndarray:
    """Return c(a, t) for every agent and task, shape (A, T), in seconds-like cost units."""
    d_m = np.linalg.norm(
        problem.agent_pos_enu_m[:, None, :] - problem.task_pos_enu_m[None, :, :], axis=2
    )
    battery = 1.0 + (BATTERY_FULL_PCT - problem.battery_pct) / BATTERY_SCALE_PCT
    urgency = np.maximum(URGENCY_FLOOR_FACTOR, URGENCY_CEILING - problem.urgency) / URGENCY_SCALE
    return d_m / problem.v_max_m_s * battery[:, None] * (urgency * problem.type_factor)[None, :]
