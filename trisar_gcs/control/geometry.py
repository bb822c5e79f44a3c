"""Vectorised geometry shared by controller and metrics: boxes, close pairs, speed clamps.

Pure: numpy and scipy only (no sockets, no clock). Points are local ENU metres.
"""

from __future__ import annotations

from collections.abc import Iterable, Sequence
from dataclasses import dataclass

import numpy as np
from scipy.spatial import cKDTree

# Above this many agents a k-d tree beats the dense (N, N) distance matrix; both give the same
# answer (tested), the switch only trades memory and time.
DENSE_NEIGHBOUR_LIMIT = 200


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
    """Return a bool array (..., M): point inside box m inflated by margin_m on every side."""
    p = points_enu_m[..., None, :]
    lo = boxes.min_enu_m - margin_m
    hi = boxes.max_enu_m + margin_m
    return np.all((p >= lo) & (p <= hi), axis=-1)


def nearest_box_points(points_enu_m: np.ndarray, boxes: BoxArrays) -> np.ndarray:
    """Return the nearest point of every box to every point, shape (N, M, 3)."""
    return np.clip(points_enu_m[:, None, :], boxes.min_enu_m, boxes.max_enu_m)


def close_pairs(positions_enu_m: np.ndarray, radius_m: float) -> tuple[np.ndarray, np.ndarray]:
    """Return index arrays (i, j), i < j, of every pair strictly closer than radius_m."""
    n = positions_enu_m.shape[0]
    if n < 2:
        empty = np.empty(0, dtype=np.intp)
        return empty, empty
    if n <= DENSE_NEIGHBOUR_LIMIT:
        diff = positions_enu_m[:, None, :] - positions_enu_m[None, :, :]
        d2 = np.einsum("ijk,ijk->ij", diff, diff)
        i, j = np.nonzero(np.triu(d2 < radius_m * radius_m, k=1))
        return i, j
    pairs = cKDTree(positions_enu_m).query_pairs(radius_m, output_type="ndarray")
    if pairs.size == 0:
        empty = np.empty(0, dtype=np.intp)
        return empty, empty
    # query_pairs counts d <= r; keep the strict comparison of the dense path.
    diff = positions_enu_m[pairs[:, 0]] - positions_enu_m[pairs[:, 1]]
    keep = np.einsum("ij,ij->i", diff, diff) < radius_m * radius_m
    return pairs[keep, 0], pairs[keep, 1]


def norms(vectors: np.ndarray) -> np.ndarray:
    """Return the Euclidean norm over the last axis (faster than np.linalg.norm on small arrays)."""
    return np.sqrt(np.einsum("...k,...k->...", vectors, vectors))


def clamp_speed(vel_m_s: np.ndarray, v_max_m_s: float) -> np.ndarray:
    """Scale every vector (..., 3) longer than v_max_m_s back to that length, keeping direction."""
    speed = norms(vel_m_s)[..., None]
    scale = np.minimum(1.0, v_max_m_s / np.maximum(speed, 1e-12))
    return vel_m_s * scale
