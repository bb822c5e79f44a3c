"""Vectorised geometry shared by controller and metrics: boxes, close pairs, speed clamps.

Pure: numpy (scipy.spatial would pull in socket) and the compiled pair searches of `kernels.py`,
no clock. Points are local ENU metres.
"""

from __future__ import annotations

from collections.abc import Iterable, Sequence
from dataclasses import dataclass

import numpy as np

# Up to this many (point, box) pairs inside_boxes compares all three axes in one array.
SMALL_BOX_CELLS = 256
# Up to this many 3-vectors squared_norms takes np.vecdot (one call beats three below it).
SMALL_VECTORS = 100


@dataclass(frozen=True, slots=True)
class BoxArrays:
    """Axis-aligned boxes as arrays: min_enu_m and max_enu_m of shape (M, 3)."""

    min_enu_m: np.ndarray
    max_enu_m: np.ndarray

    @classmethod
    def from_corners(cls, corners: Iterable[tuple[Sequence[float], Sequence[float]]]) -> BoxArrays:
        """Build from (min corner, max corner) pairs; no boxes gives arrays of shape (0, 3)."""
        pairs = list(corners)
        lo = np.array([p[0] for p in pairs], dtype=float).reshape(-1, 3)
        hi = np.array([p[1] for p in pairs], dtype=float).reshape(-1, 3)
        if np.any(hi < lo):
            raise ValueError("every box needs max_enu_m >= min_enu_m on each axis")
        lo.setflags(write=False)
        hi.setflags(write=False)
        return cls(lo, hi)

    @property
    def count(self) -> int:
        """Number of boxes M."""
        return int(self.min_enu_m.shape[0])


def inside_boxes(points_enu_m: np.ndarray, boxes: BoxArrays, margin_m: float) -> np.ndarray:
    """Return a bool array (..., M): point inside box m inflated by margin_m on every side.

    Up to SMALL_BOX_CELLS (point, box) pairs, one (..., M, 3) comparison per bound reduced over
    the axes (fewest numpy calls: 5 agents and 4 boxes take half the time); beyond, one (..., M)
    comparison per axis and bound, folded in place, since a (..., M, 3) array reduced over its
    short last axis costs four times as much with a few hundred agents and boxes. Both compare
    the same floats, so they agree exactly.
    """
    lo, hi = boxes.min_enu_m - margin_m, boxes.max_enu_m + margin_m
    if points_enu_m.size // 3 * lo.shape[0] <= SMALL_BOX_CELLS:
        p = points_enu_m[..., None, :]
        return ((p >= lo) & (p <= hi)).all(axis=-1)
    x = points_enu_m[..., 0, None]
    inside = (x >= lo[:, 0]) & (x <= hi[:, 0])
    for axis in (1, 2):
        c = points_enu_m[..., axis, None]
        inside &= c >= lo[:, axis]
        inside &= c <= hi[:, axis]
    return inside


def box_pairs(
    points_enu_m: np.ndarray, boxes: BoxArrays, margin_m: float
) -> tuple[np.ndarray, np.ndarray]:
    """Return (point, box) index arrays of every point (N, 3) inside a box inflated by margin_m.

    The pairs of np.nonzero(inside_boxes(...)), in its order (compiled: `kernels.box_pairs`).
    """
    from trisar_gcs.control import kernels  # numba, loaded on first use (kernels.py says why)

    lo, hi = kernels.frozen(boxes.min_enu_m), kernels.frozen(boxes.max_enu_m)
    return kernels.box_pairs(kernels.frozen(points_enu_m), lo, hi, float(margin_m))


def nearest_box_points(points_enu_m: np.ndarray, boxes: BoxArrays) -> np.ndarray:
    """Return the nearest point of every box to every point, shape (N, M, 3)."""
    return np.clip(points_enu_m[:, None, :], boxes.min_enu_m, boxes.max_enu_m)


def close_pairs(positions_enu_m: np.ndarray, radius_m: float) -> tuple[np.ndarray, np.ndarray]:
    """Return index arrays (i, j), i < j, of every pair strictly closer than radius_m.

    Pairs come in lexicographic order. The search sorts along x and measures only pairs whose
    x differ by less than radius_m, so its cost grows with the number of near pairs, not with
    N^2 (compiled: `kernels.close_pairs`).
    """
    from trisar_gcs.control import kernels  # numba, loaded on first use (kernels.py says why)

    return kernels.close_pairs(kernels.frozen(positions_enu_m), float(radius_m))


def squared_norms(vectors: np.ndarray) -> np.ndarray:
    """Return |v|^2 of every 3-vector (..., 3): the floats np.vecdot(v, v) gives, (x^2 + y^2) + z^2.

    Beyond SMALL_VECTORS vectors, squared in one pass and the components added as strided views:
    vecdot runs its inner loop of length 3 once per vector, which cost three times as much on the
    controller's (200 agents, particles, 3) arrays; below, the one vecdot call is the cheaper.
    """
    if vectors.size <= 3 * SMALL_VECTORS:
        return np.vecdot(vectors, vectors)
    sq = vectors * vectors
    return sq[..., 0] + sq[..., 1] + sq[..., 2]


def norms(vectors: np.ndarray) -> np.ndarray:
    """Return the Euclidean norm of every 3-vector (..., 3)."""
    return np.sqrt(squared_norms(vectors))


def clamp_speed(vel_m_s: np.ndarray, v_max_m_s: float) -> np.ndarray:
    """Scale every vector (..., 3) longer than v_max_m_s back to that length, keeping direction."""
    speed2 = squared_norms(vel_m_s)
    # v_max / max(|v|, v_max) is 1 inside the limit and v_max / |v| beyond it.
    return vel_m_s * (v_max_m_s / np.sqrt(np.maximum(speed2, v_max_m_s * v_max_m_s)))[..., None]
