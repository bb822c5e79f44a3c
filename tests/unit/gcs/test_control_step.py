"""The PSO and the control step against the paper's algorithm written out one particle at a time.

`pso_velocities` runs compiled loops over agents and particles and only looks for penalties near
each agent; the reference below is the algorithm as the paper states it, particle by particle, with
the penalties counted over every other agent and box, drawing from the generator in the order
the module documents (the P start noises of every agent, then r1 and r2 per iteration, agent and
particle). Same seed, same draws: the two must pick the same velocities.
"""

from __future__ import annotations

import math
from dataclasses import replace

import numpy as np
import pytest

from trisar_gcs.control.config import ControlConfig, ControlInput
from trisar_gcs.control.geometry import BoxArrays, close_pairs
from trisar_gcs.control.params import AvoidanceParams, PsoParams
from trisar_gcs.control.pso import penalty_reach_m, pso_velocities
from trisar_gcs.control.registry import controller
from trisar_gcs.control.repulsion import repulsion_velocities
from trisar_gcs.control.repulsion_code import peer_push, repulsion_code_step, zone_push
from trisar_gcs.control.step import control_step, off_step

V_MAX, DT = 15.0, 0.1
BOXES = BoxArrays.from_corners([((3.0, -5.0, 0.0), (8.0, 5.0, 20.0))])


def _clamp(v: np.ndarray) -> np.ndarray:
    speed = math.sqrt(float(v @ v))
    return v if speed <= V_MAX else v * (V_MAX / speed)


def _reference(
    pos: np.ndarray, target: np.ndarray, has: np.ndarray, cfg: ControlConfig, seed: int
) -> np.ndarray:
    """The paper's PSO, one agent and particle at a time."""
    pso, d_safe = cfg.pso, cfg.avoidance.d_safe_m
    rng = np.random.default_rng(seed)
    owners = [k for k in range(len(pos)) if has[k]]
    out = np.zeros((len(pos), 3))
    if not owners:
        return out
    noise = rng.normal(0.0, pso.noise_std_m_s, (len(owners), pso.particles, 3))
    r = rng.random((pso.iterations, 2, len(owners), pso.particles))

    def cost(k: int, v: np.ndarray) -> float:
        q = pos[k] + v * DT
        total = float(np.linalg.norm(q - target[k]))
        if cfg.avoidance.pso_penalties:
            near = [j for j in range(len(pos)) if j != k and np.linalg.norm(q - pos[j]) < d_safe]
            lo, hi = cfg.boxes.min_enu_m - d_safe, cfg.boxes.max_enu_m + d_safe
            boxes = [b for b in range(cfg.boxes.count) if np.all((lo[b] <= q) & (q <= hi[b]))]
            total += pso.collision_penalty * (len(near) + len(boxes))
        return total

    for row, k in enumerate(owners):
        delta = target[k] - pos[k]
        dist = float(np.linalg.norm(delta))
        base = delta / dist * min(V_MAX, dist) if dist > 0 else np.zeros(3)
        vel = [_clamp(base + noise[row, m]) for m in range(pso.particles)]
        best = [v.copy() for v in vel]
        best_cost = [cost(k, v) for v in vel]
        for it in range(pso.iterations):
            g = best[int(np.argmin(best_cost))]
            for m in range(pso.particles):
                r1, r2 = r[it, 0, row, m], r[it, 1, row, m]
                v = pso.inertia * vel[m] + pso.c1 * r1 * (best[m] - vel[m])
                vel[m] = _clamp(v + pso.c2 * r2 * (g - vel[m]))
                c = cost(k, vel[m])
                if c < best_cost[m]:
                    best[m], best_cost[m] = vel[m].copy(), c
        out[k] = best[int(np.argmin(best_cost))]
    return out


SCENES = {
    "open air": (
        np.array([[0.0, 0, 10], [40.0, 0, 10], [0.0, 40, 10]]),
        np.array([[100.0, 0, 10], [40.0, 0.5, 10.2], [0.0, 40, 10]]),
        np.array([True, True, False]),
    ),
    "a neighbour and a box ahead": (
        np.array([[0.0, 0, 10], [1.0, 2.6, 10], [-1.0, 0, 10], [0.2, -2.0, 10.5]]),
        np.array([[30.0, 0, 10], [1.0, -30, 10], [-1.0, 0, 10], [30.0, -2, 10]]),
        np.array([True, True, True, True]),
    ),
    # Penalties are looked for only near each agent: crowded, beside the box, every other
    # agent holding, and the reference counting over all of them.
    "thirty in a crowd": (
        np.random.default_rng(11).uniform([-2.0, -8.0, 5.0], [12.0, 8.0, 15.0], (30, 3)),
        np.random.default_rng(12).uniform([-30.0, -30.0, 5.0], [30.0, 30.0, 15.0], (30, 3)),
        np.arange(30) % 2 == 0,
    ),
}


@pytest.mark.parametrize("scene", list(SCENES))
@pytest.mark.parametrize("penalties", [True, False])
@pytest.mark.parametrize("seed", [0, 1, 2])
def test_the_pso_picks_what_the_papers_algorithm_picks(
    scene: str, penalties: bool, seed: int
) -> None:
    pos, target, has = SCENES[scene]
    pso = PsoParams(particles=8, iterations=6)
    cfg = ControlConfig(V_MAX, DT, pso, AvoidanceParams(pso_penalties=penalties), BOXES)
    got = pso_velocities(pos, target, has, cfg, np.random.default_rng(seed))
    np.testing.assert_allclose(got, _reference(pos, target, has, cfg, seed), atol=1e-9)


def test_the_penalty_reach_is_d_safe_plus_one_full_speed_step() -> None:
    cfg = ControlConfig(12.0, 0.2, PsoParams(), AvoidanceParams(d_safe_m=3.0))
    assert penalty_reach_m(cfg) == pytest.approx(3.0 + 12.0 * 0.2)


def _cost(
    step: list[float],
    offset: list[float],
    neighbours: tuple[list[float], ...] = (),
    box: tuple[list[float], list[float]] | None = None,
    penalty: float = 1.0,
) -> float:
    """One candidate's cost, scored as the PSO scores it with d_safe 2.5 and dt 1 s.

    step = v dt, offset = p - target, each neighbour as p - p_neighbour, the box as its centre
    - p and its half extents.
    """
    from trisar_gcs.control import kernels

    centre, half = np.empty((0, 3)), np.empty((0, 3))
    if box:
        centre, half = np.array([box[0]]), np.array([box[1]]) + 2.5
    cost = np.empty((1, 1))
    kernels.score(
        np.array([[step]], dtype=float),
        np.array([offset], dtype=float),
        1.0,
        cost,
        np.zeros(len(neighbours), dtype=np.intp),
        np.array(neighbours, dtype=float).reshape(-1, 3),
        np.zeros(len(centre), dtype=np.intp),
        centre,
        half,
        2.5,
        penalty,
    )
    return float(cost[0, 0])


def test_a_neighbour_exactly_d_safe_from_q_is_not_penalised_one_just_inside_is() -> None:
    # The neighbour at (3.5, 0, 0): a step of 1 m leaves q 2.5 m from it, one of 1.25 m 2.25 m.
    assert _cost([1.0, 0, 0], [1.0, 0, 0], ([-3.5, 0, 0],), penalty=100.0) == 2.0
    assert _cost([1.25, 0, 0], [1.0, 0, 0], ([-3.5, 0, 0],), penalty=100.0) == 102.25


def test_q_exactly_on_a_box_inflated_by_d_safe_is_penalised() -> None:
    # BOXES seen from (0, 0, 10): its west face at x = 3 inflated to x = 0.5.
    box = ([5.5, 0.0, 0.0], [2.5, 5.0, 10.0])
    assert _cost([0.5, 0, 0], [0.0, 0, 0], box=box, penalty=100.0) == 100.5
    assert _cost([0.25, 0, 0], [0.0, 0, 0], box=box, penalty=100.0) == 0.25


def test_a_candidates_cost_is_its_distance_to_the_target_plus_a_penalty_per_hit() -> None:
    # q = (0.5, 0, 10) lies on the inflated box and 2 m from a neighbour: two penalties.
    box = ([5.5, 0.0, 0.0], [2.5, 5.0, 10.0])
    offset = [-0.5, -4.0, 0.0]  # the target at (0.5, 4, 10): 4 m from q
    assert _cost([0.5, 0, 0], offset, ([-0.5, -2.0, 0],), box, 7.0) == pytest.approx(4.0 + 2 * 7.0)
    assert _cost([0.5, 0, 0], offset) == pytest.approx(4.0)


# Two agents 1 m apart (inside d_safe), both holding: repulsion pushes them apart.
CLOSE = ControlInput(
    pos_enu_m=np.array([[0.0, 0, 10], [1.0, 0, 10]]),
    vel_enu_m_s=np.zeros((2, 3)),
    target_enu_m=np.zeros((2, 3)),
    has_target=np.array([False, False]),
)


@pytest.mark.parametrize(("repulsion", "penalties"), [(True, False), (False, True), (True, True)])
def test_the_off_level_switches_every_avoidance_off(repulsion: bool, penalties: bool) -> None:
    cfg = ControlConfig(V_MAX, DT, PsoParams(), AvoidanceParams(repulsion=True), BOXES)
    assert np.abs(control_step(*_args(CLOSE), cfg, np.random.default_rng(0))).max() > 0.1
    flown = replace(cfg, avoidance=AvoidanceParams(repulsion=repulsion, pso_penalties=penalties))
    assert np.all(off_step(CLOSE, flown, np.random.default_rng(0)) == 0.0)


def _args(state: ControlInput) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    return state.pos_enu_m, state.target_enu_m, state.has_target


def test_the_public_codes_level_keeps_the_pso_penalties_whatever_the_scenario_says() -> None:
    # An agent heading for a target through a neighbour 2.5 m ahead: with penalties the chosen
    # q keeps d_safe from it; the scenario's pso_penalties = False does not switch them off.
    state = ControlInput(
        pos_enu_m=np.array([[0.0, 0, 10], [3.95, 0, 10]]),
        vel_enu_m_s=np.zeros((2, 3)),
        target_enu_m=np.array([[100.0, 0, 10], [3.95, 0, 10]]),
        has_target=np.array([True, False]),
    )
    for penalties in (True, False):
        cfg = ControlConfig(V_MAX, DT, PsoParams(), AvoidanceParams(pso_penalties=penalties))
        for seed in range(5):
            v = repulsion_code_step(state, cfg, np.random.default_rng(seed))
            assert np.linalg.norm(state.pos_enu_m[0] + v[0] * DT - state.pos_enu_m[1]) >= 2.5


# ---- The paper's repulsion (k_rep (d_safe - d) / d_safe away from each neighbour and box) ----

REPULSE = AvoidanceParams()  # d_safe 2.5 m, k_rep 3 m/s: 1.8 m/s at 1 m
NO_BOXES = BoxArrays.from_corners([])


def test_a_pair_beyond_d_safe_but_within_the_pso_s_reach_is_not_pushed() -> None:
    pos = np.array([[0.0, 0, 10], [3.0, 0, 10]])  # 3 m apart: a pair for the PSO's 4 m reach
    assert close_pairs(pos, penalty_reach_m(ControlConfig(V_MAX, DT)))[0].size == 1
    assert np.all(repulsion_velocities(pos, NO_BOXES, REPULSE) == 0.0)


def test_a_neighbours_push_and_a_boxs_push_add_up() -> None:
    # Both agents are 1 m from each other and 1 m south of a box's south face (y = 1).
    box = BoxArrays.from_corners([((-5.0, 1.0, 0.0), (5.0, 10.0, 20.0))])
    pos = np.array([[0.0, 0, 10], [1.0, 0, 10]])
    got = repulsion_velocities(pos, box, REPULSE)
    np.testing.assert_allclose(got, [[-1.8, -1.8, 0.0], [1.8, -1.8, 0.0]])


def test_integer_positions_get_a_float_push() -> None:
    got = repulsion_velocities(np.array([[0, 0, 10], [1, 0, 10]]), NO_BOXES, REPULSE)
    np.testing.assert_allclose(got, [[-1.8, 0.0, 0.0], [1.8, 0.0, 0.0]])


# ---- What a caller is told ------------------------------------------------------------------


@pytest.mark.parametrize(
    ("shapes", "message"),
    [
        (((2, 3), (1, 3), (2, 3), (2,)), "positions, velocities and targets must all be (N, 3)"),
        (((2, 3), (2, 3), (2, 3), (3,)), "has_target must be (N,)"),
    ],
)
def test_a_control_input_of_the_wrong_shape_says_which_shape_it_needs(
    shapes: tuple[tuple[int, ...], ...], message: str
) -> None:
    pos, vel, target, has = shapes
    with pytest.raises(ValueError) as raised:
        ControlInput(np.zeros(pos), np.zeros(vel), np.zeros(target), np.zeros(has, dtype=bool))
    assert str(raised.value) == message


def test_an_unknown_controller_is_refused_with_the_known_ones_listed() -> None:
    with pytest.raises(ValueError) as raised:
        controller("nope")
    assert (
        str(raised.value) == "controller 'nope' is not one of off, orca, repulsion, repulsion-code"
    )


# ---- The public code's pushes: (N, 3) float arrays whatever the positions' dtype -------------


@pytest.mark.parametrize(
    "boxes",
    [BoxArrays.from_corners([]), BoxArrays.from_corners([((100.0, 100.0, 0.0), (110, 110, 20))])],
)
def test_no_zone_near_gives_a_zero_float_push_per_drone(boxes: BoxArrays) -> None:
    got = zone_push(np.array([[0, 0, 10], [5, 0, 10], [0, 5, 10]]), boxes, 2.5)
    assert got.shape == (3, 3) and got.dtype == np.float64 and not got.any()


def test_the_peer_push_of_integer_positions_is_a_float_one() -> None:
    got = peer_push(np.array([[0, 0, 10], [1, 0, 10]]), 2.5)
    assert got.dtype == np.float64
    np.testing.assert_allclose(got[:, 0], [-10.0, 10.0])  # min(10, 2 (2.5 / 1)^2)


def test_after_the_warm_up_no_step_waits_for_a_compile() -> None:
    # Integer limits, writable boxes, and positions as ints, read-only (a fleet snapshot's) or
    # strided: each would be a signature of its own if the wrappers passed them on as they are.
    from trisar_gcs.control import kernels
    from trisar_gcs.control.geometry import box_pairs
    from trisar_gcs.control.step import warm_up

    boxes = BoxArrays(np.array([[3.0, -5.0, 0.0]]), np.array([[8.0, 5.0, 20.0]]))
    cfg = ControlConfig(15, 1, PsoParams(), AvoidanceParams(d_safe_m=3), boxes)
    warm_up(cfg)
    compiled = [kernels.pso, kernels.repulsion, kernels.close_pairs, kernels.box_pairs]
    before = [len(k.signatures) for k in compiled]
    read_only = np.array([[0.0, 0, 10], [1.0, 0, 10], [4.0, 0, 10]])
    read_only.setflags(write=False)
    for pos in (np.array([[0, 0, 10], [1, 0, 10], [4, 0, 10]]), read_only, read_only[::-1]):
        control_step(pos, pos + 5, np.array([True, False, True]), cfg, np.random.default_rng(0))
        close_pairs(pos, 2.0)
        box_pairs(pos, boxes, 1.0)
    assert [len(k.signatures) for k in compiled] == before
