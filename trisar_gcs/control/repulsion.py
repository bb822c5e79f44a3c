"""The paper's linear repulsion term for neighbours and obstacles, vectorised over all agents.

r_i = k_rep * sum_j unit(p_i - p_j) * (d_safe - d_ij) / d_safe over every neighbour or obstacle j
strictly closer than d_safe; for an obstacle p_j is the nearest point of its (uninflated) box.
A coincident pair (d = 0) has no direction and contributes nothing.

Pure core: numpy only.
"""

from __future__ import annotations

import numpy as np

from trisar_gcs.control.geometry import BoxArrays, box_pairs, close_pairs, keep_box_pairs, norms
from trisar_gcs.control.params import AvoidanceParams


def _push(away_m: np.ndarray, dist_m: np.ndarray, avoidance: AvoidanceParams) -> np.ndarray:
    """Return k_rep * unit(away) * (d_safe - d) / d_safe, zero where d == 0 or d >= d_safe."""
    d_safe = avoidance.d_safe_m
    active = (dist_m > 0.0) & (dist_m < d_safe)
    safe_dist = np.where(active, dist_m, 1.0)
    gain = np.where(active, avoidance.k_rep_m_s * (d_safe - dist_m) / (d_safe * safe_dist), 0.0)
    return away_m * gain[..., None]


def repulsion_velocities(
    pos_enu_m: np.ndarray,
    boxes: BoxArrays,
    avoidance: AvoidanceParams,
    near: tuple[np.ndarray, np.ndarray] | None = None,
    near_boxes: tuple[np.ndarray, np.ndarray] | None = None,
) -> np.ndarray:
    """Return the repulsion velocity (N, 3) in m/s of every agent from neighbours and boxes.

    `near` may pass close_pairs(pos_enu_m, r) for any r >= d_safe to reuse (pairs beyond d_safe
    contribute nothing), `near_boxes` box_pairs(pos_enu_m, boxes, r), narrowed here to d_safe.
    """
    out = np.zeros_like(pos_enu_m, dtype=float)
    i, j = near if near is not None else close_pairs(pos_enu_m, avoidance.d_safe_m)
    if i.size:
        away = pos_enu_m[i] - pos_enu_m[j]
        push = _push(away, norms(away), avoidance)
        for axis in range(3):
            out[:, axis] += np.bincount(i, push[:, axis], minlength=out.shape[0])
            out[:, axis] -= np.bincount(j, push[:, axis], minlength=out.shape[0])
    if boxes.count:
        # Only boxes within d_safe on every axis can push (a superset of those within d_safe).
        d_safe = avoidance.d_safe_m
        if near_boxes is None:
            rows, idx = box_pairs(pos_enu_m, boxes, d_safe)
        else:  # few pairs: narrowing them is cheap, pushing by zero from the rest is not
            rows, idx = keep_box_pairs(pos_enu_m, boxes, *near_boxes, d_safe)
        if rows.size:
            p = pos_enu_m[rows]
            away = p - np.clip(p, boxes.min_enu_m[idx], boxes.max_enu_m[idx])
            push = _push(away, norms(away), avoidance)
            for axis in range(3):
                out[:, axis] += np.bincount(rows, push[:, axis], minlength=out.shape[0])
    return out
