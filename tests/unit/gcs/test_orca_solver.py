"""ORCA's velocity solver (`solve_velocity`) against references that do not share its method.

The solver is RVO2-3D's incremental linear program: the velocity closest to the preference within
the v_max sphere and every half-space (v - p) . n >= 0, or, when the half-spaces leave no room,
the one that least violates the agents' half-spaces (soft) while keeping the obstacles' (hard).
Both are checked against enumerations that do not share its method: the projection onto a
convex set is the projection onto the meet of its active planes, on the sphere or not, so the
closest feasible candidate over every set of at most three planes is it; the least violation is
found the same way in (v, t), over vertices of four planes and meets with the sphere. Instances
are drawn from a seed, half of them with normals from a few axis and diagonal directions, so that
parallel and opposite planes, where the solver branches, come up; hand-worked cases pin the
degenerate ones (a plane parallel to a meet, a slab of no width, a plane touching the sphere).
"""

from __future__ import annotations

import itertools

import numpy as np
import pytest

from trisar_gcs.control.orca import solve_velocity

R = 2.0  # the speed sphere's radius
FEW_NORMALS = np.array(
    [(1, 0, 0), (-1, 0, 0), (0, 1, 0), (0, -1, 0), (0, 0, 1), (0, 0, -1), (1, 1, 0), (-1, 1, 0)],
    dtype=float,
)
FEW_NORMALS /= np.linalg.norm(FEW_NORMALS, axis=1, keepdims=True)
Plane = tuple[float, float, float, float, float, float]


def _violation(planes: list[Plane], v: np.ndarray) -> np.ndarray:
    """(p - v) . n per plane: > 0 where v is on the forbidden side."""
    rows = np.array(planes, dtype=float).reshape(-1, 6)
    return ((rows[:, :3] - v) * rows[:, 3:]).sum(axis=1)


def _halfspaces(planes: list[Plane]) -> tuple[np.ndarray, np.ndarray]:
    """(normals, offsets): the permitted side is normals @ v >= offsets."""
    rows = np.array(planes, dtype=float).reshape(-1, 6)
    return rows[:, 3:], (rows[:, :3] * rows[:, 3:]).sum(axis=1)


def _meet(a: np.ndarray, b: np.ndarray) -> tuple[np.ndarray, np.ndarray] | None:
    """The affine set a @ v = b as (its point nearest the origin, projector on its directions);
    None if the rows of a are dependent."""
    if a.shape[0] == 0:
        return np.zeros(3), np.eye(3)
    gram = a @ a.T
    if abs(np.linalg.det(gram)) < 1e-12:
        return None
    pinv = a.T @ np.linalg.inv(gram)
    return pinv @ b, np.eye(3) - pinv @ a


def _on_sphere(centre: np.ndarray, along: np.ndarray, direction: np.ndarray, r: float) -> list:
    """Points of the meet (centre, projector along) on the sphere |v| = r farthest along
    direction; where direction is normal to the meet, one point per axis of the meet each way
    (any point will do then, and where other planes cut the circle, a meet of one more plane
    has them)."""
    rest = r * r - centre @ centre
    if rest < 0:
        return []
    d = along @ direction
    if np.linalg.norm(d) > 1e-12:
        return [centre + np.sqrt(rest) * d / np.linalg.norm(d)]
    axes = [e / np.linalg.norm(e) for e in along.T if np.linalg.norm(e) > 1e-6]
    return [centre + sign * np.sqrt(rest) * e for e in axes for sign in (1.0, -1.0)]


def _projection(planes: list[Plane], q: np.ndarray, r: float) -> np.ndarray | None:
    """Closest point to q of {|v| <= r} and every plane, by enumerating active sets: the
    projection of q on the meet of at most three planes, or that of the meet with the sphere."""
    normals, offsets = _halfspaces(planes)
    best, best_d = None, np.inf
    for k in range(4):
        for active in itertools.combinations(range(len(planes)), k):
            meet = _meet(normals[list(active)], offsets[list(active)])
            if meet is None:
                continue
            centre, along = meet
            on_planes = centre + along @ (q - centre)
            for v in [on_planes, *_on_sphere(centre, along, q - centre, r)]:
                if v @ v > r * r + 1e-9 or np.any(normals @ v < offsets - 1e-9):
                    continue
                if (v - q) @ (v - q) < best_d:
                    best, best_d = v, (v - q) @ (v - q)
    return best


def _least_violation(hard: list[Plane], soft: list[Plane], r: float) -> float:
    """min over |v| <= r meeting the hard planes of the largest soft violation t, exactly.

    In (v, t) the soft planes are n . v + t >= n . p. The optimum has four of the planes active
    (a vertex) or the sphere and some planes: one soft plane s fixes t = n_s . p - n_s . v, the
    others hold v on a meet where t is least at v = centre + rho * unit(n_s on the meet).
    """
    n_h, b_h = _halfspaces(hard) if hard else (np.empty((0, 3)), np.empty(0))
    n_s, b_s = _halfspaces(soft)
    rows = np.vstack(
        [np.hstack([n_s, np.ones((len(soft), 1))]), np.hstack([n_h, np.zeros((len(hard), 1))])]
    )
    offsets = np.concatenate([b_s, b_h])
    candidates = []
    for active in itertools.combinations(range(len(rows)), 4):
        a = rows[list(active)]
        if abs(np.linalg.det(a)) > 1e-12:
            candidates.append(np.linalg.solve(a, offsets[list(active)]))
    for first in range(len(soft)):
        others = [i for i in range(len(rows)) if i != first]
        for k in range(3):
            for active in itertools.combinations(others, k):
                # soft: (n_i - n_first) . v = b_i - b_first; hard: n_h . v = b_h
                a = rows[list(active), :3] - rows[list(active), 3:] * n_s[first]
                b = offsets[list(active)] - rows[list(active), 3] * b_s[first]
                meet = _meet(a, b)
                for v in [] if meet is None else _on_sphere(*meet, n_s[first], r):
                    candidates.append(np.append(v, b_s[first] - n_s[first] @ v))
    feasible = [
        x[3]
        for x in candidates
        if x[:3] @ x[:3] <= r * r + 1e-9 and np.all(rows @ x >= offsets - 1e-9)
    ]
    return min(feasible)


def _random_plane(rng: np.random.Generator, few: bool) -> Plane:
    normal = FEW_NORMALS[rng.integers(len(FEW_NORMALS))] if few else rng.normal(size=3)
    normal = normal / np.linalg.norm(normal)
    point = normal * rng.uniform(-0.9 * R, 0.9 * R) + rng.normal(size=3) * 0.3 * R
    return (*point.tolist(), *normal.tolist())  # type: ignore[return-value]


def _instances(seed: int, count: int) -> list[tuple[list[Plane], list[Plane], tuple]]:
    """(hard, soft, preference) triples whose hard planes leave room within the sphere."""
    rng = np.random.default_rng(seed)
    out = []
    while len(out) < count:
        few = len(out) % 2 == 0
        hard = [_random_plane(rng, few) for _ in range(rng.integers(0, 3))]
        soft = [_random_plane(rng, few) for _ in range(rng.integers(1, 6))]
        pref = tuple((rng.normal(size=3) * R).tolist())
        if _projection(hard, np.zeros(3), R) is not None:
            out.append((hard, soft, pref))
    return out


INSTANCES = _instances(seed=11, count=120)


def _split() -> tuple[list, list]:
    feasible, infeasible = [], []
    for hard, soft, pref in INSTANCES:
        want = _projection(hard + soft, np.array(pref), R)
        (feasible if want is not None else infeasible).append((hard, soft, pref, want))
    return feasible, infeasible


FEASIBLE, INFEASIBLE = _split()


def test_the_instances_cover_both_cases() -> None:
    assert len(FEASIBLE) >= 50 and len(INFEASIBLE) >= 30


def test_with_room_the_velocity_is_the_closest_one_to_the_preference() -> None:
    for hard, soft, pref, want in FEASIBLE:
        got = np.array(solve_velocity(hard, soft, pref, R))
        np.testing.assert_allclose(got, want, atol=1e-7, err_msg=f"{hard=} {soft=} {pref=}")


def test_without_room_the_velocity_least_violates_the_agents_planes_and_keeps_the_rest() -> None:
    for hard, soft, pref, _ in INFEASIBLE:
        got = np.array(solve_velocity(hard, soft, pref, R))
        context = f"{hard=} {soft=} {pref=}"
        assert got @ got <= R * R + 1e-9, context
        if hard:
            assert _violation(hard, got).max() <= 1e-9, context
        least = _least_violation(hard, soft, R)
        assert least > 0.0, context
        assert _violation(soft, got).max() == pytest.approx(least, abs=1e-6), context


@pytest.mark.parametrize(
    ("planes", "pref", "want"),
    [
        # Parallel planes facing the same way: the farther one binds, whichever comes first.
        ([(1.0, 0, 0, 1, 0, 0), (0.5, 0, 0, 1, 0, 0)], (0.0, 1.0, 0.0), (1.0, 1.0, 0.0)),
        ([(0.5, 0, 0, 1, 0, 0), (1.0, 0, 0, 1, 0, 0)], (0.0, 1.0, 0.0), (1.0, 1.0, 0.0)),
        # A slab 0.5 <= x <= 1 with the preference beyond it, then a third plane y >= 0.5.
        ([(0.5, 0, 0, 1, 0, 0), (1.0, 0, 0, -1, 0, 0)], (3.0, 0.0, 0.0), (1.0, 0.0, 0.0)),
        (
            [(0.5, 0, 0, 1, 0, 0), (1.0, 0, 0, -1, 0, 0), (0, 0.5, 0, 0, 1, 0)],
            (3.0, 0.0, 0.0),
            (1.0, 0.5, 0.0),
        ),
        # The preference outside the sphere and two planes meeting on it: x >= 1.2, y >= 1.2
        # meet the r = 2 sphere at z = +-sqrt(4 - 2.88); the preference picks the upper one.
        (
            [(1.2, 0, 0, 1, 0, 0), (0, 1.2, 0, 0, 1, 0)],
            (0.0, 0.0, 5.0),
            (1.2, 1.2, np.sqrt(4 - 2 * 1.44)),
        ),
    ],
)
def test_hand_worked_cases_with_parallel_and_meeting_planes(
    planes: list[Plane], pref: tuple, want: tuple
) -> None:
    assert solve_velocity([], planes, pref, R) == pytest.approx(want, abs=1e-9)


def test_opposite_planes_meet_halfway_and_a_hard_plane_wins() -> None:
    # v_x >= 1 and v_x <= -1 cannot both hold: least violation is v_x = 0 (1 each way);
    # with v_x >= 1 hard, the soft v_x <= -1 is violated by 2 instead.
    ahead, behind = (1.0, 0, 0, 1, 0, 0), (-1.0, 0, 0, -1, 0, 0)
    assert solve_velocity([], [ahead, behind], (0.0, 0.5, 0.0), R)[0] == pytest.approx(0.0)
    assert solve_velocity([ahead], [behind], (0.0, 0.5, 0.0), R)[0] == pytest.approx(1.0)
    # Three soft planes x >= 1, y >= 1, x + y <= -1 (n = -(1, 1)/sqrt 2): the least-violating
    # point is on x = y, where the violations 1 - x and (2 x + 1) / sqrt 2 are equal.
    diag = (-0.5, -0.5, 0.0, -1 / np.sqrt(2), -1 / np.sqrt(2), 0.0)
    x = (1 - 1 / np.sqrt(2)) / (1 + np.sqrt(2))
    got = solve_velocity([], [ahead, (0, 1.0, 0, 0, 1, 0), diag], (0.0, 0.0, 0.0), R)
    assert got[:2] == pytest.approx((x, x), abs=1e-9)


X_AT_LEAST_1 = (1.0, 0.0, 0.0, 1.0, 0.0, 0.0)
Y_AT_LEAST_1 = (0.0, 1.0, 0.0, 0.0, 1.0, 0.0)
Z_AT_LEAST_1 = (0.0, 0.0, 1.0, 0.0, 0.0, 1.0)
X_AT_MOST_1 = (1.0, 0.0, 0.0, -1.0, 0.0, 0.0)
DOWN_DIAGONAL = -np.array([1.0, 1.0, 0.0]) / np.sqrt(2)  # the normal of x + y <= c


def _x_plus_y_at_most(c: float) -> Plane:
    return (c / 2, c / 2, 0.0, *DOWN_DIAGONAL.tolist())  # type: ignore[return-value]


def test_a_plane_parallel_to_the_meet_of_two_others_is_checked_and_the_later_ones_too() -> None:
    # x + y >= 0 is parallel to the line x = y = 1 (met last, from x >= 1 and y >= 1) and holds
    # on it; z >= 1, after it, still has to cut that line: the answer is (1, 1, 1).
    x_plus_y_positive = (0.0, 0.0, 0.0, *(-DOWN_DIAGONAL).tolist())
    planes = [x_plus_y_positive, Z_AT_LEAST_1, Y_AT_LEAST_1, X_AT_LEAST_1]
    assert solve_velocity([], planes, (0.0, 0.0, 0.0), R) == pytest.approx((1, 1, 1), abs=1e-12)


def test_a_plane_parallel_to_the_meet_of_two_others_that_excludes_it_leaves_no_room() -> None:
    # x + y <= 1.5 against x >= 1 and y >= 1: no room; the least violation has all three equal,
    # 1 - x = 1 - y = (x + y - 1.5) / sqrt 2, so x = y = 1 - t with t = 0.5 / (2 + sqrt 2).
    t = 0.5 / (2 + np.sqrt(2))
    got = solve_velocity([], [_x_plus_y_at_most(1.5), Y_AT_LEAST_1, X_AT_LEAST_1], (0, 0, 0), R)
    assert got[:2] == pytest.approx((1 - t, 1 - t), abs=1e-9)


def test_a_plane_holding_the_meet_of_two_others_on_its_boundary_leaves_exactly_that_line() -> None:
    # x + y <= 2 through (1, 1, 0) with x >= 1 and y >= 1: room only on the line x = y = 1,
    # whose point nearest the preference (0, 0, 0.5) is (1, 1, 0.5).
    planes = [_x_plus_y_at_most(2.0), Y_AT_LEAST_1, X_AT_LEAST_1]
    assert solve_velocity([], planes, (0.0, 0.0, 0.5), R) == pytest.approx((1, 1, 0.5), abs=1e-12)


def test_a_slab_of_no_width_still_leaves_its_one_point() -> None:
    # x >= 1 and x <= 1 pin x; with y >= 1 and z >= 1 the closest point to (0, 0, 0) is (1, 1, 1).
    planes = [X_AT_LEAST_1, X_AT_MOST_1, Y_AT_LEAST_1, Z_AT_LEAST_1]
    assert solve_velocity([], planes, (0.0, 0.0, 0.0), R) == pytest.approx((1, 1, 1), abs=1e-12)


def test_a_plane_touching_the_sphere_leaves_its_one_point() -> None:
    # x >= 2 touches the r = 2 sphere at (2, 0, 0); with y >= 0 that point is the only answer.
    planes = [(0.0, 0.0, 0.0, 0.0, 1.0, 0.0), (2.0, 0.0, 0.0, 1.0, 0.0, 0.0)]
    assert solve_velocity([], planes, (0.0, -1.0, 1.0), R) == pytest.approx((2, 0, 0), abs=1e-12)
