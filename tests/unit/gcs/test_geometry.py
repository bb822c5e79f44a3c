"""The shared geometry: boxes as read-only float arrays, inclusive box tests, strict close pairs.

Expected values are worked out by hand on exactly representable coordinates, so that the
boundaries (a point on an inflated face, a pair exactly the radius apart) are tested as such.
"""

from __future__ import annotations

import numpy as np
import pytest

from trisar_gcs.control import geometry
from trisar_gcs.control.geometry import BoxArrays, box_pairs, close_pairs, inside_boxes


def test_boxes_are_read_only_float_arrays_even_from_integer_corners() -> None:
    boxes = BoxArrays.from_corners([((0, 0, 0), (10, 20, 30)), ((1, 2, 3), (4, 5, 6))])
    assert boxes.count == 2
    assert boxes.min_enu_m.dtype == np.float64 and boxes.max_enu_m.dtype == np.float64
    assert boxes.min_enu_m.shape == (2, 3) and boxes.max_enu_m.tolist()[1] == [4.0, 5.0, 6.0]
    for array in (boxes.min_enu_m, boxes.max_enu_m):
        with pytest.raises(ValueError, match="read-only"):
            array[0, 0] = 99.0


def test_a_box_of_no_thickness_is_a_box_and_an_inverted_one_is_refused() -> None:
    flat = BoxArrays.from_corners([((0.0, 0.0, 5.0), (10.0, 10.0, 5.0))])  # a roof, 0 m tall
    assert flat.count == 1
    with pytest.raises(ValueError, match=r"^every box needs max_enu_m >= min_enu_m on each axis$"):
        BoxArrays.from_corners([((0.0, 0.0, 0.0), (10.0, -1.0, 5.0))])


@pytest.fixture(params=["whole", "per-axis"])
def box_path(request: pytest.FixtureRequest, monkeypatch: pytest.MonkeyPatch) -> str:
    """Run inside_boxes on all axes at once (small inputs), or axis by axis (large ones)."""
    monkeypatch.setattr(geometry, "SMALL_BOX_CELLS", 10**6 if request.param == "whole" else 0)
    return str(request.param)


def test_a_point_on_an_inflated_face_is_inside(box_path: str) -> None:
    boxes = BoxArrays.from_corners([((0.0, 0.0, 0.0), (10.0, 10.0, 10.0))])
    on_faces = [[-1.0, 5, 5], [11.0, 5, 5], [5, -1.0, 5], [5, 11.0, 5], [5, 5, -1.0], [5, 5, 11.0]]
    beyond = [[-1.25, 5, 5], [11.5, 5, 5], [5, -1.5, 5], [5, 11.25, 5], [5, 5, -2.0], [5, 5, 11.5]]
    got = inside_boxes(np.array(on_faces + beyond, dtype=float), boxes, 1.0)[:, 0]
    assert got.tolist() == [True] * 6 + [False] * 6
    # (..., M): one column per box, for points of any leading shape
    two = BoxArrays.from_corners([((0.0, 0.0, 0.0), (10.0, 10.0, 10.0)), ((20, 0, 0), (30, 1, 1))])
    grid = np.array([[[5.0, 5, 5], [25.0, 0.5, 0.5]], [[15.0, 5, 5], [21.0, 1.5, 0]]])
    assert inside_boxes(grid, two, 0.5).tolist() == [
        [[True, False], [False, True]],
        [[False] * 2, [False, True]],
    ]


def test_both_box_paths_agree_on_random_points(monkeypatch: pytest.MonkeyPatch) -> None:
    rng = np.random.default_rng(4)
    low = rng.uniform(0.0, 90.0, (30, 3))
    boxes = BoxArrays(low, low + rng.uniform(0.0, 15.0, (30, 3)))
    points = rng.uniform(-5.0, 110.0, (3, 40, 3))
    monkeypatch.setattr(geometry, "SMALL_BOX_CELLS", 10**6)
    whole = inside_boxes(points, boxes, 2.5)
    monkeypatch.setattr(geometry, "SMALL_BOX_CELLS", 0)
    per_axis = inside_boxes(points, boxes, 2.5)
    assert whole.shape == (3, 40, 30) and whole.any() and not whole.all()
    assert np.array_equal(whole, per_axis)


def test_box_pairs_are_the_cells_inside_boxes_marks_in_its_order(box_path: str) -> None:
    rng = np.random.default_rng(5)
    low = rng.uniform(0.0, 90.0, (30, 3))
    boxes = BoxArrays(low, low + rng.uniform(0.0, 15.0, (30, 3)))
    points = rng.uniform(-5.0, 110.0, (40, 3))
    points[0] = low[3] - 2.5  # on the inflated corner: inside
    rows, idx = box_pairs(points, boxes, 2.5)
    want = np.nonzero(inside_boxes(points, boxes, 2.5))
    assert rows.size > 1 and (rows[0], idx[0]) == (0, 3)
    assert np.array_equal(rows, want[0]) and np.array_equal(idx, want[1])


def test_pairs_exactly_the_radius_apart_are_not_close() -> None:
    # 40 agents 2.5 m apart on x; agent 40 is (1.5, 2) from agent 0: 2.5 m (a 3-4-5 triangle)
    # though only 1.5 m apart along x; agent 41 at (1.5, -1.5) is 2.12 m from 0, and agent 1
    # at 2.5 m is 2.24 m from 40 and 1.80 m from 41.
    pos = np.zeros((42, 3))
    pos[:40, 0] = 2.5 * np.arange(40)
    pos[40] = (1.5, 2.0, 0.0)
    pos[41] = (1.5, -1.5, 0.0)
    i, j = close_pairs(pos, 2.5)
    assert list(zip(i.tolist(), j.tolist(), strict=True)) == [(0, 41), (1, 40), (1, 41)]
    assert i.dtype == np.intp and j.dtype == np.intp


def test_no_close_pairs_gives_empty_index_arrays() -> None:
    pos = np.zeros((40, 3))
    pos[:, 0] = 10.0 * np.arange(40)
    i, j = close_pairs(pos, 2.5)
    assert i.shape == j.shape == (0,)
    assert i.dtype == np.intp and j.dtype == np.intp
    assert pos[i].shape == (0, 3)  # usable as indices


def test_the_nearest_point_of_a_box_is_the_point_clipped_to_it_on_every_axis() -> None:
    boxes = BoxArrays.from_corners([((0.0, 0.0, 0.0), (10.0, 10.0, 10.0))])
    points = np.array([[-3.0, 5.0, 12.0], [4.0, 6.0, 7.0], [15.0, -2.0, -1.0]])
    got = geometry.nearest_box_points(points, boxes)
    assert got.shape == (3, 1, 3)
    assert got[:, 0].tolist() == [[0.0, 5.0, 10.0], [4.0, 6.0, 7.0], [10.0, 0.0, 0.0]]


@pytest.mark.parametrize("shape", [(7, 3), (200, 10, 3)])
def test_squared_norms_are_the_floats_of_vecdot_on_both_paths(shape: tuple[int, ...]) -> None:
    rng = np.random.default_rng(6)
    vectors = rng.normal(0.0, 15.0, shape) * rng.choice([1e-6, 1.0, 1e6], shape)
    assert np.array_equal(geometry.squared_norms(vectors), np.vecdot(vectors, vectors))
