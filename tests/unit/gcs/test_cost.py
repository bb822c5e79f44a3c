"""The paper's cost function against hand-computed values, and problems built from a scenario."""

from __future__ import annotations

import numpy as np
import pytest

from trisar_gcs.allocation import AllocationProblem, CostParams, cost_matrix
from trisar_gcs.mission.problem import allocation_problem
from trisar_gcs.mission.scenario import TargetType, default_scenario_path, load_scenario


def _problem(
    agents: list[tuple[float, float, float]],
    batteries: list[float],
    tasks: list[tuple[float, float, float]],
    urgency: list[float],
    factor: list[float],
    *,
    v_max_m_s: float = 15.0,
) -> AllocationProblem:
    return AllocationProblem(
        agent_ids=tuple(f"A{i}" for i in range(len(agents))),
        agent_pos_enu_m=np.array(agents, dtype=float).reshape(-1, 3),
        battery_pct=np.array(batteries, dtype=float),
        task_ids=tuple(f"T{i}" for i in range(len(tasks))),
        task_pos_enu_m=np.array(tasks, dtype=float).reshape(-1, 3),
        urgency=np.array(urgency, dtype=float),
        type_factor=np.array(factor, dtype=float),
        v_max_m_s=v_max_m_s,
        cost=CostParams(),
    )


def test_hand_computed_values() -> None:
    # c = d / v_max * (1 + (100 - b) / 50) * max(0.1, 11 - u) / 10 * tau
    p = _problem(
        agents=[(0, 0, 0), (0, 0, 15)],
        batteries=[100, 50],
        tasks=[(3, 4, 0), (0, 0, 30), (0, 0, 0)],
        urgency=[10, 1, 10.95],
        factor=[1.0, 1.25, 1.0],
    )
    c = cost_matrix(p)
    assert c.shape == (2, 3)
    # agent 0 (full battery) to task 0: d = 5 -> 5/15 * 1 * 0.1 * 1
    assert c[0, 0] == pytest.approx(5 / 15 * 1 * 0.1)
    # agent 1 (50 %: factor 2) to the rooftop task 1 (u = 1: factor 1.0): d = 15 -> 1 * 2 * 1 * 1.25
    assert c[1, 1] == pytest.approx(2.5)
    # agent 0 to task 1: d = 30 -> 2 * 1 * 1.0 * 1.25
    assert c[0, 1] == pytest.approx(2.5)
    # u = 10.95: 11 - u = 0.05 is floored at 0.1; agent 1 to task 2: d = 15 -> 1 * 2 * 0.01
    assert c[1, 2] == pytest.approx(0.02)
    # an agent standing on its task costs nothing
    assert c[0, 2] == 0.0


def test_empty_battery_triples_the_cost() -> None:
    p = _problem([(0, 0, 0), (0, 0, 0)], [100, 0], [(30, 0, 0)], [6], [1.0])
    c = cost_matrix(p)
    assert c[1, 0] == pytest.approx(3 * c[0, 0])
    assert c[0, 0] == pytest.approx(30 / 15 * 0.5)


def test_v_max_scales_inversely() -> None:
    slow = cost_matrix(_problem([(0, 0, 0)], [100], [(10, 0, 0)], [5], [1.0], v_max_m_s=5.0))
    fast = cost_matrix(_problem([(0, 0, 0)], [100], [(10, 0, 0)], [5], [1.0], v_max_m_s=10.0))
    assert slow[0, 0] == pytest.approx(2 * fast[0, 0])


@pytest.mark.parametrize(
    ("field", "value", "message"),
    [
        ("battery_pct", np.array([101.0]), "outside"),
        ("battery_pct", np.array([1.0, 2.0]), "shape"),
        ("urgency", np.array([np.nan]), "finite"),
        ("v_max_m_s", 0.0, "> 0"),
    ],
)
def test_invalid_problems_raise(field: str, value: object, message: str) -> None:
    kwargs = {
        "agent_ids": ("A",),
        "agent_pos_enu_m": np.zeros((1, 3)),
        "battery_pct": np.array([100.0]),
        "task_ids": ("T",),
        "task_pos_enu_m": np.ones((1, 3)),
        "urgency": np.array([5.0]),
        "type_factor": np.array([1.0]),
        "v_max_m_s": 15.0,
        "cost": CostParams(),
    }
    kwargs[field] = value
    with pytest.raises(ValueError, match=message):
        AllocationProblem(**kwargs)  # type: ignore[arg-type]


def test_from_scenario_defaults() -> None:
    s = load_scenario(default_scenario_path())
    p = allocation_problem(s)
    assert p.agent_ids == ("UAV_1", "UAV_2", "UAV_3")
    assert p.agent_pos_enu_m.tolist() == [list(a.spawn_enu_m) for a in s.search_agents()]
    assert p.battery_pct.tolist() == [100.0] * 3
    assert p.task_ids == tuple(t.target_id for t in s.targets)
    assert p.type_factor.tolist() == [
        1.25 if t.target_type is TargetType.ROOFTOP else 1.0 for t in s.targets
    ]
    assert p.urgency.tolist() == [t.urgency for t in s.targets]
    assert p.v_max_m_s == 15.0


def test_from_scenario_subset_for_reallocation() -> None:
    s = load_scenario(default_scenario_path())
    targets = s.jittered_targets(np.random.default_rng(1))[5:]
    p = allocation_problem(
        s,
        targets,
        agent_pos_enu_m=np.array([[1.0, 2.0, 3.0], [4.0, 5.0, 6.0]]),
        battery_pct=np.array([80.0, 60.0]),
        agent_ids=("UAV_1", "UAV_3"),
    )
    assert (p.n_agents, p.n_tasks) == (2, 3)
    assert p.task_ids == ("T6", "T7", "T8")
    assert p.task_pos_enu_m.tolist() == [list(t.pos_enu_m) for t in targets]
    d = np.linalg.norm(np.subtract(targets[0].pos_enu_m, (4.0, 5.0, 6.0)))
    expected = d / 15 * (1 + 40 / 50) * (11 - 5) / 10 * 1.0
    assert cost_matrix(p)[1, 0] == pytest.approx(expected)
