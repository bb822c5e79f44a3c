"""ORCA's half-spaces, checked against the velocity obstacle's definition, not its formulas.

For agents i, j with c = p_j - p_i, combined radius R and horizon tau, the truncated velocity
obstacle is the union of the balls B(s c, s R), s >= 1 / tau: the relative velocities that close
the gap within tau. It is convex, with support function h(n) = (c . n + R) / tau where
c . n <= -R (infinite elsewhere), so the signed distance of x = v_i - v_j to its boundary is the
largest x . n - h(n) over those unit normals (found here by brute force over a dense set of
them), the nearest boundary point is x + u with u = -distance n, and the plane's normal is n.
Closer than R, the obstacle is instead the ball B(c / dt, R / dt): out of overlap within a step.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from trisar_gcs.control.geometry import BoxArrays
from trisar_gcs.control.orca import (
    OrcaParams,
    agent_planes,
    climb_when_walled,
    obstacle_planes,
    orca_velocities,
    veer_right,
)

RADIUS, TAU, DT = 1.0, 2.0, 0.1
BIG_R = 2 * RADIUS


def _fibonacci_sphere(n: int) -> np.ndarray:
    k = np.arange(n) + 0.5
    z = 1 - 2 * k / n
    a = math.pi * (1 + 5**0.5) * k
    return np.stack([np.sqrt(1 - z * z) * np.cos(a), np.sqrt(1 - z * z) * np.sin(a), z], axis=1)


SPHERE = _fibonacci_sphere(40_000)


def _normals_of_the_obstacle(c: np.ndarray) -> np.ndarray:
    """Unit normals n with c . n <= -R: the grid's, plus a dense ring on the edge c . n = -R."""
    inside = SPHERE[SPHERE @ c <= -BIG_R]
    axis = c / np.linalg.norm(c)
    side = np.cross(axis, [0.3, 0.5, 0.8])
    side /= np.linalg.norm(side)
    other = np.cross(axis, side)
    sin_t = BIG_R / np.linalg.norm(c)
    a = np.linspace(0, 2 * math.pi, 20_000, endpoint=False)[:, None]
    ring = np.sqrt(1 - sin_t**2) * (np.cos(a) * side + np.sin(a) * other) - sin_t * axis
    return np.vstack([inside, ring])


def _signed_distance(c: np.ndarray, x: np.ndarray) -> tuple[float, np.ndarray]:
    """max over the obstacle's normals of x . n - h(n), and the normal where it is reached."""
    normals = _normals_of_the_obstacle(c)
    values = normals @ x - (normals @ c + BIG_R) / TAU
    best = int(values.argmax())
    return float(values[best]), normals[best]


def _inside_obstacle(c: np.ndarray, y: np.ndarray) -> bool:
    """Some ball B(s c, s R), s in a dense range from 1 / tau, holds y strictly."""
    s = np.geomspace(1 / TAU, 1e4 / TAU, 20_000)[:, None]
    return bool((np.linalg.norm(y - s * c, axis=1) < s[:, 0] * BIG_R - 1e-9).any())


def _pair_plane(c: np.ndarray, x: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Agent 0 at the origin moving at x, agent 1 at c at rest: (u, normal) of each agent."""
    pos, vel = np.array([[0.0, 0, 0], c]), np.array([x, [0.0, 0, 0]])
    owner, point, normal = agent_planes(pos, vel, RADIUS, tau_s=TAU, dt_s=DT, max_neighbours=1)
    assert owner.tolist() == [0, 1]
    return 2 * (point - vel), normal, owner


def _cases() -> list[tuple[np.ndarray, np.ndarray]]:
    rng = np.random.default_rng(5)
    out = []
    for _ in range(40):
        c = rng.normal(size=3) * rng.uniform(1.5, 6.0)
        c *= max(1.0, 1.05 * BIG_R / np.linalg.norm(c))  # not yet closer than R
        scale = rng.choice([0.05, 0.5, 2.0, 8.0])
        x = rng.choice([0.0, 1.0, 2.0]) * c / TAU + rng.normal(size=3) * scale
        out.append((c, x))
    # just past the cut-off sphere's centre c / tau, moving on: the cone's side is nearest
    c = np.array([5.0, 0.0, 0.0])
    out += [(c, c / TAU + np.array([0.1, 0.05, 0.0])), (c, c / TAU + np.array([0.02, 0, 0.01]))]
    return out


@pytest.mark.parametrize(("c", "x"), _cases())
def test_the_plane_is_the_nearest_boundary_point_of_the_velocity_obstacle(
    c: np.ndarray, x: np.ndarray
) -> None:
    u, normal, _ = _pair_plane(c, x)
    distance, best = _signed_distance(c, x)
    n = normal[0]
    assert np.linalg.norm(n) == pytest.approx(1.0)
    # u is the signed distance along the normal, and the normal is the one that reaches it
    assert u[0] == pytest.approx(-distance * n, abs=2e-3 * (1 + np.linalg.norm(x)))
    assert n @ best == pytest.approx(1.0, abs=1e-3)
    # the plane through x + u with normal n leaves every ball B(s c, s R) on its far side
    y = x + u[0]
    assert n @ c + BIG_R <= 1e-9 and (n @ c + BIG_R) / TAU <= n @ y + 1e-9
    # each agent takes half, the other one the opposite half
    assert u[1] == pytest.approx(-u[0], abs=1e-9) and normal[1] == pytest.approx(-n, abs=1e-9)


@pytest.mark.parametrize(
    "c",
    [
        np.array([5.0, 0.0, 0.0]),  # along x: the side is found from z
        np.array([0.0, 0.0, 5.0]),  # straight above: from x instead
        np.array([5e-10, 0.0, 5.0]),  # all but straight above: from x as well
        np.array([2.1, 0.0, 0.0]),  # just outside R: the cone is nearly a half-space
    ],
)
@pytest.mark.parametrize("k", [0.9, 2.0])  # closing at k c (inside the obstacle past 1 / tau)
def test_a_head_on_approach_gets_a_plane_off_the_cone_that_leaves_it(
    c: np.ndarray, k: float
) -> None:
    x = k * c
    u, normal, _ = _pair_plane(c, x)
    distance, _ = _signed_distance(c, x)
    n = normal[0]
    assert np.linalg.norm(n) == pytest.approx(1.0)
    assert np.linalg.norm(u[0]) == pytest.approx(abs(distance), rel=2e-3, abs=1e-9)
    assert not _inside_obstacle(c, x + u[0])  # x + u is on the boundary, not in the obstacle
    assert n @ c + BIG_R <= 1e-9  # the normal is the cone's, facing away from agent j
    assert normal[1] == pytest.approx(-n, abs=1e-9)


def test_all_but_head_on_at_speed_still_gets_a_unit_normal_off_the_cone() -> None:
    # Closing at 10 m/s with 5e-10 m/s across the axis: too little to give the side, so the
    # head-on choice is made; the normal is the cone's all the same.
    c = np.array([5.0, 0.0, 0.0])
    u, normal, _ = _pair_plane(c, 2 * c + np.array([0.0, 5e-10, 0.0]))
    assert np.linalg.norm(normal[0]) == pytest.approx(1.0)
    assert normal[0] @ c == pytest.approx(-BIG_R)
    assert np.linalg.norm(u[0]) == pytest.approx(2 * BIG_R)  # depth k R, k = 2


@pytest.mark.parametrize("x", [[0.0, 0.0, 0.0], [3.0, 1.0, 0.0], [-4.0, 0.0, 2.0]])
def test_agents_already_closer_than_r_are_separated_within_one_step(x: list[float]) -> None:
    c = np.array([1.5, 0.5, 0.0])  # |c| < R = 2
    u, normal, _ = _pair_plane(c, np.array(x))
    after = c - (np.array(x) + u[0]) * DT  # the gap after one step at the new relative velocity
    assert np.linalg.norm(after) == pytest.approx(BIG_R)
    centre = c / DT  # the obstacle is the ball B(c / dt, R / dt): u reaches its edge straight
    assert np.linalg.norm(u[0]) == pytest.approx(abs(BIG_R / DT - np.linalg.norm(x - centre)))
    assert normal[0] == pytest.approx((x - centre) / np.linalg.norm(x - centre))


@pytest.mark.parametrize("count", [0, 1])
@pytest.mark.parametrize("neighbours", [0, 3])
def test_fewer_than_two_agents_or_no_neighbours_give_no_planes(count: int, neighbours: int) -> None:
    pos = np.zeros((count, 3))
    owner, point, normal = agent_planes(
        pos, pos, RADIUS, tau_s=TAU, dt_s=DT, max_neighbours=neighbours
    )
    assert owner.dtype == np.intp and owner.shape == (0,)
    assert point.shape == (0, 3) and normal.shape == (0, 3)


def test_neighbours_at_equal_distance_keep_their_index_order() -> None:
    # Agent 0 has 20 neighbours at exactly 10 m (6-8-10 triangles and the axes), all at rest:
    # each plane faces straight away from its neighbour, in the neighbours' index order.
    eights = [(a * 6.0, b * 8.0, 0.0) for a in (1, -1) for b in (1, -1)]
    eights += [(a * 8.0, 0.0, b * 6.0) for a in (1, -1) for b in (1, -1)]
    eights += [(0.0, a * 6.0, b * 8.0) for a in (1, -1) for b in (1, -1)]
    axes = [(10.0, 0, 0), (-10.0, 0, 0), (0, 10.0, 0), (0, -10.0, 0), (0, 0, 10.0), (0, 0, -10.0)]
    ring = np.array(eights + axes + [(-6.0, -8.0, 0.0), (8.0, 6.0, 0.0)])
    pos = np.vstack([[0.0, 0, 0], ring])
    owner, _, normal = agent_planes(
        pos, np.zeros_like(pos), RADIUS, tau_s=TAU, dt_s=DT, max_neighbours=20
    )
    np.testing.assert_allclose(normal[owner == 0], -ring[:20] / 10.0, atol=1e-12)


# ---- Boxes ----------------------------------------------------------------------------------

BOX = BoxArrays.from_corners([((0.0, 0.0, 0.0), (10.0, 10.0, 20.0))])


def test_no_boxes_give_no_planes() -> None:
    owner, point, normal = obstacle_planes(
        np.zeros((2, 3)), BoxArrays.from_corners([]), 1.0, tau_s=TAU, dt_s=DT, reach_m=50.0
    )
    assert owner.dtype == np.intp and owner.shape == (0,)
    assert point.shape == (0, 3) and normal.shape == (0, 3)


def test_outside_a_box_the_plane_faces_away_from_its_nearest_point_at_dist_over_tau() -> None:
    # 1 m of inflation: agent 0 is 5 m from the face x = -1 (dist 5), agent 1 beyond reach.
    pos = np.array([[-6.0, 5.0, 5.0], [-60.0, 5.0, 5.0], [-4.0, -4.0, 5.0]])
    owner, point, normal = obstacle_planes(pos, BOX, 1.0, tau_s=TAU, dt_s=DT, reach_m=20.0)
    assert owner.tolist() == [0, 2]
    assert normal[0] == pytest.approx((-1, 0, 0)) and point[0] == pytest.approx((2.5, 0, 0))
    # agent 2 is off the inflated corner (-1, -1): 3 m along x and y, dist 3 sqrt 2
    diag = np.array([-1.0, -1.0, 0.0]) / np.sqrt(2)
    assert normal[1] == pytest.approx(diag)
    assert point[1] == pytest.approx(-diag * 3 * np.sqrt(2) / TAU)


@pytest.mark.parametrize(
    ("p", "exit_normal", "depth"),
    [
        ((0.5, 5.0, 5.0), (-1, 0, 0), 1.5),  # 1.5 m in from x = -1
        ((5.0, 9.0, 5.0), (0, 1, 0), 2.0),  # 2 m in from y = 11
        ((5.0, 5.0, 20.5), (0, 0, 1), 0.5),  # 0.5 m below the inflated roof z = 21
        ((5.0, 0.0, 5.0), (0, -1, 0), 1.0),  # 1 m in from y = -1
        ((9.5, 5.0, 5.0), (1, 0, 0), 1.5),  # 1.5 m in from x = 11
    ],
)
def test_inside_a_box_the_plane_leaves_by_the_shallowest_face_within_a_step(
    p: tuple[float, float, float], exit_normal: tuple[int, int, int], depth: float
) -> None:
    owner, point, normal = obstacle_planes(
        np.array([p]), BOX, 1.0, tau_s=TAU, dt_s=DT, reach_m=20.0
    )
    assert owner.tolist() == [0]
    assert normal[0] == pytest.approx(exit_normal)
    assert point[0] == pytest.approx(np.array(exit_normal) * depth / DT)


def test_inside_and_outside_agents_together_each_get_their_own_plane() -> None:
    pos = np.array([[-6.0, 5.0, 5.0], [0.5, 5.0, 5.0]])
    _, point, normal = obstacle_planes(pos, BOX, 1.0, tau_s=TAU, dt_s=DT, reach_m=20.0)
    assert normal.tolist() == [[-1.0, 0.0, 0.0], [-1.0, 0.0, 0.0]]
    assert point == pytest.approx(np.array([[2.5, 0, 0], [-15.0, 0, 0]]))


# ---- The preference -------------------------------------------------------------------------


@pytest.mark.parametrize("dtype", [int, float])
def test_veer_right_turns_clockwise_seen_from_above_and_leaves_its_input(dtype: type) -> None:
    vel = np.array([[10, 0, 3], [0, 10, -1]], dtype=dtype)
    out = veer_right(vel, math.radians(30))
    c, s = math.cos(math.radians(30)), math.sin(math.radians(30))
    assert out == pytest.approx(np.array([[10 * c, -10 * s, 3], [10 * s, 10 * c, -1]]))
    assert vel.tolist() == [[10, 0, 3], [0, 10, -1]]


WALL_NORMAL = np.array([[0.0, -1.0, 0.0]])  # the south face of a building to the north


@pytest.mark.parametrize(
    ("pref", "dist", "climb"),
    [
        ((0.0, 10.0, 0.0), 1.0, 10.0),  # straight in, 1 m off: the blocked 10 m/s goes up
        ((0.0, 10.0, 0.0), 2.0, None),  # 2 m off (near is 1.5 m): not yet
        ((6.0, 8.0, 0.0), 1.0, 8.0),  # 37 degrees off straight in: the 8 m/s part climbs
        ((8.66, 5.0, 0.0), 1.0, None),  # 60 degrees off: slides along instead
        ((0.0, 0.5, 0.0), 1.0, 0.5),  # slow, straight in: the cosine, not the speed, decides
    ],
)
def test_a_preference_into_a_side_face_close_by_turns_up(
    pref: tuple[float, float, float], dist: float, climb: float | None
) -> None:
    offset = -WALL_NORMAL * dist  # the plane's point times tau: -n dist
    out = climb_when_walled(np.array([pref]), np.array([0]), offset, WALL_NORMAL, 1.5)
    assert out[0, :2] == pytest.approx(pref[:2])
    assert out[0, 2] == pytest.approx(climb if climb is not None else 0.0)


# ---- The whole step -------------------------------------------------------------------------

V_MAX, D_SAFE = 15.0, 2.5
QUIET = OrcaParams(veer_right_deg=0.0, jitter_m_s=0.0)
TAU_DEFAULT = QUIET.time_horizon_s(V_MAX)  # 3 s
INFLATE = D_SAFE + QUIET.margin_m  # 3 m


def _alone(
    pos: tuple[float, float, float], pref: tuple, params: OrcaParams, rng: np.random.Generator
) -> np.ndarray:
    return orca_velocities(
        np.array([pos]),
        np.zeros((1, 3)),
        np.array([pref]),
        boxes=BOX,
        d_safe_m=D_SAFE,
        v_max_m_s=V_MAX,
        dt_s=DT,
        params=params,
        rng=rng,
    )[0]


@pytest.mark.parametrize("gap", [5.0, 20.0, 44.0])  # from the inflated face; reach is 47.5 m
def test_a_box_ahead_limits_the_closing_speed_to_gap_over_tau(gap: float) -> None:
    pos = (-INFLATE - gap, 5.0, 5.0)
    got = _alone(pos, (V_MAX, 0.0, 0.0), QUIET, np.random.default_rng(0))
    assert got == pytest.approx((min(V_MAX, gap / TAU_DEFAULT), 0.0, 0.0))


def test_a_wall_close_ahead_turns_the_preference_into_a_climb_and_a_far_one_does_not() -> None:
    # 1 m from the inflated south face (near = v_max dt = 1.5 m), heading straight north.
    got = _alone((5.0, -INFLATE - 1.0, 5.0), (0.0, V_MAX, 0.0), QUIET, np.random.default_rng(0))
    assert got == pytest.approx((0.0, 1.0 / TAU_DEFAULT, math.sqrt(V_MAX**2 - 1 / 9)))
    got = _alone((5.0, -INFLATE - 5.0, 5.0), (0.0, V_MAX, 0.0), QUIET, np.random.default_rng(0))
    assert got == pytest.approx((0.0, 5.0 / TAU_DEFAULT, 0.0))


def test_the_preference_is_veered_then_jittered_from_the_generator() -> None:
    params = OrcaParams(veer_right_deg=20.0, jitter_m_s=0.3)
    pref = (3, 4, 1)  # integers, far from any box: the answer is the jittered preference
    got = _alone((-100.0, -100.0, 5.0), pref, params, np.random.default_rng(9))
    c, s = math.cos(math.radians(20)), math.sin(math.radians(20))
    noise = np.random.default_rng(9).normal(0.0, 0.3, (1, 3))[0]
    assert got == pytest.approx(np.array([3 * c + 4 * s, -3 * s + 4 * c, 1]) + noise)


def test_without_jitter_the_generator_is_not_drawn_from() -> None:
    rng = np.random.default_rng(4)
    _alone((-100.0, -100.0, 5.0), (1.0, 0.0, 0.0), QUIET, rng)
    assert rng.random() == np.random.default_rng(4).random()
