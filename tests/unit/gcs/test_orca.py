"""ORCA's guarantee on constructed encounters, flown on point masses (p += v dt).

If every agent runs ORCA and flies its velocity exactly, no two come closer than the sum of their
radii, 2 r = d_safe + 2 margin; boxes are kept out of by d_safe + margin. Every encounter also
has to resolve: each agent reaches its goal (ORCA alone would let symmetric ones deadlock).
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from trisar_gcs.control.geometry import BoxArrays, inside_boxes
from trisar_gcs.control.orca import OrcaParams, orca_velocities, solve_velocity

D_SAFE, V_MAX, DT = 2.5, 15.0, 0.1
PARAMS = OrcaParams()
TWO_R = 2 * PARAMS.radius_m(D_SAFE)
TOLERANCE_M = 0.05  # the least-violation fallback of a crowded step gives up centimetres


def _fly(
    start: np.ndarray, goal: np.ndarray, boxes: BoxArrays | None = None, steps: int = 600
) -> tuple[float, float, int, int]:
    """Return (closest pair distance, farthest agent from its goal, steps, box steps)."""
    boxes = boxes if boxes is not None else BoxArrays.from_corners([])
    rng = np.random.default_rng(7)
    p, v = start.astype(float), np.zeros_like(start, dtype=float)
    closest, in_box, flown = math.inf, 0, 0
    for flown in range(1, steps + 1):  # noqa: B007 (returned below)
        delta = goal - p
        dist = np.linalg.norm(delta, axis=1, keepdims=True)
        pref = delta / np.maximum(dist, 1e-9) * np.minimum(V_MAX, dist / DT)
        v = orca_velocities(
            p,
            v,
            pref,
            boxes=boxes,
            d_safe_m=D_SAFE,
            v_max_m_s=V_MAX,
            dt_s=DT,
            params=PARAMS,
            rng=rng,
        )
        assert np.all(np.linalg.norm(v, axis=1) <= V_MAX + 1e-9)
        p = p + v * DT
        gaps = np.linalg.norm(p[:, None] - p[None], axis=2)
        np.fill_diagonal(gaps, np.inf)
        closest = min(closest, float(gaps.min()))
        in_box += int(inside_boxes(p, boxes, D_SAFE).sum())
        if np.linalg.norm(goal - p, axis=1).max() < 1.0:
            break
    return closest, float(np.linalg.norm(goal - p, axis=1).max()), flown, in_box


def _ring(n: int, radius: float, z: float = 10.0) -> np.ndarray:
    a = 2 * np.pi * np.arange(n) / n
    return np.stack([radius * np.cos(a), radius * np.sin(a), np.full(n, z)], axis=1)


ENCOUNTERS = {
    "head-on": (np.array([[-30.0, 0, 10], [30, 0, 10]]), np.array([[30.0, 0, 10], [-30, 0, 10]])),
    "crossing": (np.array([[-30.0, 0, 10], [0, -30, 10]]), np.array([[30.0, 0, 10], [0, 30, 10]])),
    "head-on, one climbing": (
        np.array([[-30.0, 0, 5], [30, 0, 10]]),
        np.array([[30.0, 0, 15], [-30, 0, 10]]),
    ),
    "four-way": (_ring(4, 30.0), -_ring(4, 30.0) * np.array([1, 1, -1])),
    "20 swapping across a ring": (_ring(20, 30.0), -_ring(20, 30.0) * np.array([1, 1, -1])),
}


@pytest.mark.parametrize("name", list(ENCOUNTERS))
def test_no_pair_comes_closer_than_two_radii_and_every_agent_arrives(name: str) -> None:
    start, goal = ENCOUNTERS[name]
    closest, left, steps, _ = _fly(start, goal)
    assert closest >= TWO_R - TOLERANCE_M > D_SAFE
    assert left < 1.0, f"{name}: an agent is still {left:.1f} m from its goal after {steps} steps"


def test_straight_lines_that_do_not_meet_are_flown_unchanged() -> None:
    start = np.array([[-30.0, 0, 10], [-30, 20, 10]])
    goal = start + np.array([60.0, 0, 0])
    closest, left, steps, _ = _fly(start, goal)
    assert closest == pytest.approx(20.0, abs=0.5) and left < 1.0 and steps <= 45


def test_a_leg_past_a_building_corner_keeps_out_of_its_inflated_box() -> None:
    # The metropolis' T6 -> T8 leg: the straight line cuts office_se's inflated corner 2.8 m deep.
    boxes = BoxArrays.from_corners([((18.0, -32.0, 0.0), (32.0, -18.0, 15.0))])
    start, goal = np.array([[35.0, 0.0, 3.0]]), np.array([[0.0, -35.0, 3.0]])
    _, left, _, in_box = _fly(start, goal, boxes)
    assert in_box == 0 and left < 1.0


def test_the_solver_returns_the_preference_when_it_is_allowed_and_meets_every_plane() -> None:
    plane = (1.0, 0.0, 0.0, 1.0, 0.0, 0.0)  # v_x >= 1
    assert solve_velocity([], [plane], (5.0, 2.0, 0.0), V_MAX) == (5.0, 2.0, 0.0)
    vx, vy, vz = solve_velocity([], [plane], (-5.0, 2.0, 0.0), V_MAX)
    assert (vx, vy, vz) == pytest.approx((1.0, 2.0, 0.0))
    # Two planes that cannot both hold: v_x >= 1 and v_x <= -1; the least violation is v_x = 0.
    opposite = (-1.0, 0.0, 0.0, -1.0, 0.0, 0.0)
    vx, _, _ = solve_velocity([], [plane, opposite], (3.0, 0.0, 0.0), V_MAX)
    assert vx == pytest.approx(0.0, abs=1e-9)
    # A hard plane is kept even then.
    vx, _, _ = solve_velocity([plane], [opposite], (3.0, 0.0, 0.0), V_MAX)
    assert vx >= 1.0 - 1e-9


def test_orca_is_deterministic_by_seed() -> None:
    start, goal = ENCOUNTERS["20 swapping across a ring"]
    assert _fly(start, goal, steps=30) == _fly(start, goal, steps=30)


def test_an_agent_whose_goal_is_straight_behind_a_building_climbs_over_it() -> None:
    # ORCA alone stops it at the wall (the closest velocity on the wall's plane is ~0).
    boxes = BoxArrays.from_corners([((-7.0, 10.0, 0.0), (7.0, 24.0, 15.0))])
    start, goal = np.array([[0.5, 0.0, 3.0]]), np.array([[0.5, 40.0, 3.0]])
    _, left, steps, in_box = _fly(start, goal, boxes)
    assert in_box == 0 and left < 1.0 and steps < 200


@pytest.mark.parametrize(
    "fields",
    [
        {"accel_limit_m_s2": 0.0},
        {"accel_limit_m_s2": -1.0},
        {"margin_m": -0.1},
        {"max_neighbours": -1},
    ],
)
def test_orca_parameters_out_of_range_are_refused(fields: dict[str, float]) -> None:
    with pytest.raises(
        ValueError, match=r"^accel_limit_m_s2 must be > 0, margin_m and max_neighbours >= 0$"
    ):
        OrcaParams(**fields)


def test_orca_parameters_at_their_bounds_are_accepted() -> None:
    params = OrcaParams(accel_limit_m_s2=1e-9, margin_m=0.0, max_neighbours=0)
    assert (params.margin_m, params.max_neighbours) == (0.0, 0)
