"""The repulsion the TriSAR paper's public code flies (trishield_core), for readers of that code.

Drone-drone: for each peer with 0 < d < d_safe, the unit vector away from it with z set to 0
(not re-normalised) times min(10, 2 (d_safe / d)^2) m/s. Zones: when an agent's horizontal
distance to a zone's centre is below r + d_safe and it is lower than the zone's top + 5 m, it is
pushed along 2 * radial + 1.5 * tangential with z = 3 (normalised here, so the gain is the
speed), gain min(15, 3 ((r + d_safe) / max(0.1, d))^2) m/s. The code's zones are cylinders; for
our boxes radial is horizontal and away from the box's nearest point (from its centre when
inside), tangential is radial turned 90 degrees anticlockwise, and r is the box's horizontal
half-diagonal. The sum is added to the PSO's output (with its penalties, as the code flies it)
and clamped to v_max. Pure core: numpy only.
"""

from __future__ import annotations

from dataclasses import replace

import numpy as np

from trisar_gcs.control.config import ControlConfig, ControlInput
from trisar_gcs.control.geometry import BoxArrays, clamp_speed, close_pairs, nearest_box_points
from trisar_gcs.control.step import control_step

PEER_GAIN_M_S = 2.0
PEER_CAP_M_S = 10.0
ZONE_GAIN_M_S = 3.0
ZONE_CAP_M_S = 15.0
ZONE_HEADROOM_M = 5.0
ZONE_MIN_DIST_M = 0.1
RADIAL_WEIGHT = 2.0
TANGENTIAL_WEIGHT = 1.5
ZONE_CLIMB = 3.0


def peer_push(pos_enu_m: np.ndarray, d_safe_m: float) -> np.ndarray:
    """Return the code's drone-drone push (N, 3): horizontal, min(10, 2 (d_safe/d)^2) m/s."""
    out = np.zeros_like(pos_enu_m, dtype=float)
    i, j = close_pairs(pos_enu_m, d_safe_m)
    if i.size == 0:
        return out
    away = pos_enu_m[i] - pos_enu_m[j]
    dist = np.sqrt(np.vecdot(away, away))
    keep = dist > 0.0
    i, j, away, dist = i[keep], j[keep], away[keep], dist[keep]
    unit = away / dist[:, None]
    unit[:, 2] = 0.0
    push = unit * np.minimum(PEER_CAP_M_S, PEER_GAIN_M_S * (d_safe_m / dist) ** 2)[:, None]
    for axis in range(2):
        out[:, axis] += np.bincount(i, push[:, axis], minlength=out.shape[0])
        out[:, axis] -= np.bincount(j, push[:, axis], minlength=out.shape[0])
    return out


def zone_push(pos_enu_m: np.ndarray, boxes: BoxArrays, d_safe_m: float) -> np.ndarray:
    """Return the code's zone escape (N, 3) summed over the boxes (module docstring)."""
    if boxes.count == 0:
        return np.zeros_like(pos_enu_m, dtype=float)
    centre = (boxes.min_enu_m + boxes.max_enu_m) / 2.0
    half = (boxes.max_enu_m - boxes.min_enu_m) / 2.0
    r = np.hypot(half[:, 0], half[:, 1])  # (M,)
    top = boxes.max_enu_m[:, 2]
    from_centre = pos_enu_m[:, None, :2] - centre[None, :, :2]  # (N, M, 2)
    d = np.hypot(from_centre[..., 0], from_centre[..., 1])
    active = (d < r + d_safe_m) & (pos_enu_m[:, None, 2] < top + ZONE_HEADROOM_M)
    if not active.any():
        return np.zeros_like(pos_enu_m, dtype=float)
    radial = pos_enu_m[:, None, :2] - nearest_box_points(pos_enu_m, boxes)[..., :2]
    inside = np.hypot(radial[..., 0], radial[..., 1]) <= 0.0
    radial = np.where(inside[..., None], from_centre, radial)
    length = np.hypot(radial[..., 0], radial[..., 1])
    radial = radial / np.maximum(length, 1e-12)[..., None]
    tangential = np.stack([-radial[..., 1], radial[..., 0]], axis=-1)
    direction = np.concatenate(
        [
            RADIAL_WEIGHT * radial + TANGENTIAL_WEIGHT * tangential,
            np.full((*d.shape, 1), ZONE_CLIMB),
        ],
        axis=-1,
    )
    direction /= np.sqrt(np.vecdot(direction, direction))[..., None]
    gain = np.minimum(
        ZONE_CAP_M_S, ZONE_GAIN_M_S * ((r + d_safe_m) / np.maximum(ZONE_MIN_DIST_M, d)) ** 2
    )
    return (direction * np.where(active, gain, 0.0)[..., None]).sum(axis=1)


def repulsion_code_step(
    state: ControlInput, config: ControlConfig, rng: np.random.Generator
) -> np.ndarray:
    """The public code's level: PSO with its penalties plus peer push and zone escape."""
    d_safe = config.avoidance.d_safe_m
    vel = control_step(
        state.pos_enu_m, state.target_enu_m, state.has_target, _penalties_only(config), rng
    )
    push = peer_push(state.pos_enu_m, d_safe) + zone_push(state.pos_enu_m, config.boxes, d_safe)
    return clamp_speed(vel + push, config.v_max_m_s)


def _penalties_only(config: ControlConfig) -> ControlConfig:
    """The config with the PSO penalties on and the paper's linear repulsion off."""
    return replace(config, avoidance=replace(config.avoidance, repulsion=False, pso_penalties=True))
