"""The PSO velocity optimiser: holds at the target, cruises in open air, penalties push away."""

from __future__ import annotations

import numpy as np
import pytest

from trisar_gcs.control.config import ControlConfig
from trisar_gcs.control.geometry import BoxArrays, close_pairs
from trisar_gcs.control.params import AvoidanceParams, PsoParams
from trisar_gcs.control.pso import pso_velocities

V_MAX = 15.0
DT = 0.1


def _config(**avoid: object) -> ControlConfig:
    return ControlConfig(V_MAX, DT, PsoParams(), AvoidanceParams(**avoid))  # type: ignore[arg-type]


def _one(
    pos: tuple[float, ...],
    target: tuple[float, ...],
    cfg: ControlConfig,
    seed: int,
    others: list[tuple[float, float, float]] | None = None,
) -> np.ndarray:
    all_pos = np.array([pos, *(others or [])], dtype=float)
    targets = np.array([target] + [(0.0, 0.0, 0.0)] * (len(all_pos) - 1), dtype=float)
    has = np.zeros(len(all_pos), dtype=bool)
    has[0] = True
    return pso_velocities(all_pos, targets, has, cfg, np.random.default_rng(seed))[0]


@pytest.mark.parametrize("seed", range(20))
def test_at_the_target_the_pso_holds(seed: int) -> None:
    v = _one((10.0, -5.0, 20.0), (10.0, -5.0, 20.0), _config(), seed)
    assert np.linalg.norm(v) < 0.2


@pytest.mark.parametrize("seed", range(20))
def test_in_open_air_it_cruises_near_v_max_towards_the_target(seed: int) -> None:
    v = _one((0.0, 0.0, 10.0), (200.0, 50.0, 30.0), _config(), seed)
    speed = np.linalg.norm(v)
    heading = np.array([200.0, 50.0, 20.0]) / np.linalg.norm([200.0, 50.0, 20.0])
    assert 0.9 * V_MAX <= speed <= V_MAX + 1e-9
    assert v @ heading / speed > 0.99


def test_the_output_is_the_best_found_not_a_halved_current_candidate() -> None:
    # The public code returned the current candidate of the best particle (about v_max / 2).
    speeds = [
        np.linalg.norm(_one((0.0, 0.0, 0.0), (500.0, 0.0, 0.0), _config(), s)) for s in range(10)
    ]
    assert min(speeds) > 0.95 * V_MAX


def test_agents_without_a_target_hold_with_zero_velocity() -> None:
    pos = np.array([[0.0, 0.0, 10.0], [50.0, 0.0, 10.0]])
    tgt = np.array([[100.0, 0.0, 10.0], [100.0, 0.0, 10.0]])
    v = pso_velocities(pos, tgt, np.array([False, True]), _config(), np.random.default_rng(0))
    assert np.all(v[0] == 0.0)
    assert np.linalg.norm(v[1]) > 0.9 * V_MAX


def test_heading_base_is_distance_limited_near_the_target() -> None:
    # One candidate, no noise, no iteration: the PSO returns the target heading itself.
    cfg = ControlConfig(V_MAX, DT, PsoParams(particles=1, iterations=0, noise_std_m_s=0.0))
    target = np.array([[3.0, 4.0, 0.0], [300.0, 0.0, 0.0]])
    base = pso_velocities(np.zeros((2, 3)), target, np.ones(2, bool), cfg, np.random.default_rng(0))
    np.testing.assert_allclose(base, [[3.0, 4.0, 0.0], [15.0, 0.0, 0.0]])


# A full-speed step would put q = (1.5, 0, 10); a neighbour at 2.45 m beyond it makes that
# candidate penalised while a slightly slower one is free.
NEIGHBOUR = (1.5 + 2.45, 0.0, 10.0)


@pytest.mark.parametrize("seed", range(10))
def test_neighbour_penalty_pushes_the_chosen_candidate_out_of_d_safe(seed: int) -> None:
    start, goal = (0.0, 0.0, 10.0), (100.0, 0.0, 10.0)
    with_pen = _one(start, goal, _config(), seed, others=[NEIGHBOUR])
    without = _one(start, goal, _config(pso_penalties=False), seed, others=[NEIGHBOUR])
    q_with = np.array(start) + with_pen * DT
    q_without = np.array(start) + without * DT
    assert np.linalg.norm(q_with - NEIGHBOUR) >= 2.5
    assert np.linalg.norm(q_without - NEIGHBOUR) < 2.5


@pytest.mark.parametrize("seed", range(10))
def test_obstacle_penalty_keeps_q_outside_the_inflated_box(seed: int) -> None:
    face_x = 1.45 + 2.5  # inflated face at x = 1.45, inside a full-speed step
    boxes = BoxArrays.from_corners([((face_x, -10.0, 0.0), (face_x + 10.0, 10.0, 20.0))])
    cfg = ControlConfig(V_MAX, DT, PsoParams(), AvoidanceParams(), boxes)
    v = _one((0.0, 0.0, 10.0), (100.0, 0.0, 10.0), cfg, seed)
    assert v[0] * DT < 1.45
    off = ControlConfig(V_MAX, DT, PsoParams(), AvoidanceParams(pso_penalties=False), boxes)
    assert _one((0.0, 0.0, 10.0), (100.0, 0.0, 10.0), off, seed)[0] * DT > 1.45


def test_same_seed_same_velocities_and_every_agent_gets_its_own_best() -> None:
    rng = np.random.default_rng(3)
    pos = rng.uniform(-100, 100, (30, 3))
    tgt = rng.uniform(-100, 100, (30, 3))
    has = np.ones(30, dtype=bool)
    a = pso_velocities(pos, tgt, has, _config(), np.random.default_rng(9))
    b = pso_velocities(pos, tgt, has, _config(), np.random.default_rng(9))
    np.testing.assert_array_equal(a, b)
    heading = (tgt - pos) / np.linalg.norm(tgt - pos, axis=1, keepdims=True)
    assert np.all(np.einsum("ij,ij->i", a, heading) > 0.9 * V_MAX)


@pytest.mark.parametrize(("n", "spread"), [(0, 1.0), (1, 1.0), (2, 1.0), (30, 8.0), (300, 60.0)])
def test_close_pairs_equal_brute_force(n: int, spread: float) -> None:
    pos = np.random.default_rng(n).uniform(0, spread, (n, 3))
    d = np.linalg.norm(pos[:, None, :] - pos[None, :, :], axis=-1)
    expected = [(i, j) for i in range(n) for j in range(i + 1, n) if d[i, j] < 2.5]
    i, j = close_pairs(pos, 2.5)
    assert list(zip(i.tolist(), j.tolist(), strict=True)) == expected  # lexicographic
    assert n < 30 or expected
