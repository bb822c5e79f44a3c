"""Build an allocation problem from a scenario: its agents, targets, speed limit and costs.

The mission side knows both the scenario and the allocator's problem; allocation knows nothing
of scenarios, so the two packages depend one way only (mission -> allocation).
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from trisar_gcs.allocation.problem import BATTERY_FULL_PCT, AllocationProblem
from trisar_gcs.mission.scenario import Scenario, TargetSpec, TargetType


def allocation_problem(
    scenario: Scenario,
    targets: Sequence[TargetSpec] | None = None,
    agent_pos_enu_m: np.ndarray | None = None,
    battery_pct: np.ndarray | None = None,
    agent_ids: Sequence[str] | None = None,
) -> AllocationProblem:
    """Return the problem of allocating targets among a scenario's agents.

    Args:
        scenario: gives v_max, the cost parameters and the defaults below.
        targets: the tasks (e.g. the episode's jittered targets, or the unreached ones);
            default the scenario's targets as written.
        agent_pos_enu_m: (A, 3) positions aligned with agent_ids; default their spawns.
        battery_pct: (A,) batteries; default 100 each.
        agent_ids: the agents to allocate (e.g. the search agents still alive); default the
            scenario's search agents.
    """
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
    return AllocationProblem(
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
