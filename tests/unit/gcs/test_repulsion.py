"""The linear repulsion term against the paper's formula, for neighbours and obstacles."""

from __future__ import annotations

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st

from trisar_gcs.control.config import ControlConfig
from trisar_gcs.control.geometry import BoxArrays, clamp_speed
from trisar_gcs.control.params import AvoidanceParams
from trisar_gcs.control.repulsion import repulsion_velocities
from trisar_gcs.control.step import control_step

AV = AvoidanceParams()  # d_safe 2.5 m, k_rep 3 m/s
NO_BOXES = BoxArrays.from_corners([])


def _formula(d: float) -> float:
    return AV.k_rep_m_s * (AV.d_safe_m - d) / AV.d_safe_m


def test_a_close_pair_is_pushed_apart_by_the_formula() -> None:
    pos = np.array([[0.0, 0.0, 10.0], [1.0, 0.0, 10.0]])
    r = repulsion_velocities(pos, NO_BOXES, AV)
    np.testing.assert_allclose(r, [[-_formula(1.0), 0, 0], [_formula(1.0), 0, 0]])
    assert _formula(1.0) == 1.8


def test_contributions_of_several_neighbours_add_up() -> None:
    pos = np.array([[0.0, 0.0, 0.0], [0.0, 2.0, 0.0], [0.0, 0.0, -1.5], [10.0, 0.0, 0.0]])
    r = repulsion_velocities(pos, NO_BOXES, AV)
    np.testing.assert_allclose(r[0], [0.0, -_formula(2.0), _formula(1.5)])
    np.testing.assert_allclose(r[3], 0.0)


def test_at_or_beyond_d_safe_and_coincident_pairs_contribute_nothing() -> None:
    far = np.array([[0.0, 0.0, 0.0], [2.5, 0.0, 0.0]])
    same = np.array([[1.0, 1.0, 1.0], [1.0, 1.0, 1.0]])
    assert np.all(repulsion_velocities(far, NO_BOXES, AV) == 0.0)
    assert np.all(repulsion_velocities(same, NO_BOXES, AV) == 0.0)


def test_obstacles_push_from_the_nearest_point_of_the_box() -> None:
    boxes = BoxArrays.from_corners([((0.0, 0.0, 0.0), (10.0, 10.0, 15.0))])
    pos = np.array([[-1.0, 5.0, 5.0], [11.0, 11.0, 16.0], [5.0, 5.0, 20.0]])
    r = repulsion_velocities(pos, boxes, AV)
    np.testing.assert_allclose(r[0], [-_formula(1.0), 0.0, 0.0])
    corner = np.array([1.0, 1.0, 1.0]) / np.sqrt(3.0)
    np.testing.assert_allclose(r[1], corner * _formula(np.sqrt(3.0)))
    np.testing.assert_allclose(r[2], 0.0)


def test_control_step_adds_repulsion_then_clamps_and_the_switch_drops_it() -> None:
    pos = np.array([[0.0, 0.0, 10.0], [0.5, 0.0, 10.0]])
    tgt = np.array([[100.0, 0.0, 10.0], [0.5, 0.0, 10.0]])
    has = np.array([True, False])
    on = ControlConfig(15.0, 0.1, avoidance=AvoidanceParams(pso_penalties=False))
    off = ControlConfig(15.0, 0.1, avoidance=AvoidanceParams(repulsion=False, pso_penalties=False))
    v_on = control_step(pos, tgt, has, on, np.random.default_rng(1))
    v_off = control_step(pos, tgt, has, off, np.random.default_rng(1))
    assert np.linalg.norm(v_on[0]) <= 15.0 + 1e-9
    np.testing.assert_allclose(v_on[1], [_formula(0.5), 0.0, 0.0])
    np.testing.assert_allclose(v_off[1], 0.0)
    expected = clamp_speed(v_off[0] + [-_formula(0.5), 0.0, 0.0], 15.0)
    np.testing.assert_allclose(v_on[0], expected)


@settings(max_examples=60, deadline=None)
@given(
    st.integers(min_value=2, max_value=12),
    st.floats(min_value=1.0, max_value=30.0),
    st.integers(min_value=0, max_value=2**32 - 1),
)
def test_pair_pushes_cancel_and_commands_never_exceed_v_max(
    n: int, spread: float, seed: int
) -> None:
    rng = np.random.default_rng(seed)
    pos = rng.uniform(0.0, spread, (n, 3))
    push = repulsion_velocities(pos, NO_BOXES, AV)
    np.testing.assert_allclose(push.sum(axis=0), 0.0, atol=1e-9)  # equal and opposite
    cfg = ControlConfig(15.0, 0.1, boxes=BoxArrays.from_corners([((5, 5, 0), (9, 9, 6))]))
    vel = control_step(pos, rng.uniform(-50, 50, (n, 3)), rng.random(n) < 0.7, cfg, rng)
    assert np.all(np.linalg.norm(vel, axis=1) <= 15.0 + 1e-9)
