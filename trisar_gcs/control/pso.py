"""The per-agent PSO velocity optimiser of the TriSAR paper, vectorised over all agents at once.

Every control step each agent k draws P fresh candidate velocities around its target heading
(base = unit(target - p) * min(v_max, |target - p|) + N(0, sigma^2) per axis, clamped to v_max),
scores them at the projected position q = p + v dt, runs K iterations of
v <- w v + c1 r1 (v_best_m - v) + c2 r2 (v_best_g - v) (r1, r2 ~ U(0, 1), one draw per candidate
and iteration, as the paper's scalar r), and returns the global best found: the lowest-cost
velocity of its own population (bests are per agent, never shared). Arrays are (N, P, 3).

Penalties are only looked for where they can occur: a clamped candidate keeps q within
v_max dt of p, so only neighbours within d_safe + v_max dt and boxes within that reach of p are
checked (found once per step), which keeps a step cheap for any fleet size.

Pure core: numpy, parameters and an rng; no sockets, no clock.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from trisar_gcs.control.config import ControlConfig
from trisar_gcs.control.geometry import box_pairs, clamp_speed, close_pairs, norms, squared_norms


def target_heading(pos_enu_m: np.ndarray, target_enu_m: np.ndarray, v_max_m_s: float) -> np.ndarray:
    """Return base = unit(target - p) * min(v_max, |target - p|), shape (N, 3); 0 at the target."""
    delta = target_enu_m - pos_enu_m
    dist = norms(delta)[:, None]
    return delta / np.maximum(dist, 1e-12) * np.minimum(v_max_m_s, dist)


def penalty_reach_m(config: ControlConfig) -> float:
    """Return d_safe + v_max dt: no neighbour or box farther than this can penalise a candidate."""
    return config.avoidance.d_safe_m + config.v_max_m_s * config.dt_s


@dataclass(frozen=True, slots=True)
class PenaltyPairs:
    """Who can be penalised this step: (row, neighbour) and (row, box) pairs, found once.

    Rows index the optimised agents (pos_enu_m[owner]). Everything is relative to the row's
    own position, so a candidate is tested by its step s = v dt alone: neighbour j is hit when
    |s + (p - p_j)| < d_safe, box b when |s - (c_b - p)| <= h_b + d_safe on every axis (centre
    c_b, half extents h_b). `flat` maps every pair's P candidates to their cell of the (R, P)
    count, so one bincount adds all.
    """

    neighbour_rows: np.ndarray  # (E,)
    neighbour_rel_m: np.ndarray  # (E, 3) p_row - p_neighbour
    box_rows: np.ndarray  # (Eb,)
    box_centre_rel_m: np.ndarray  # (Eb, 3) box centre - p_row
    box_half_m: np.ndarray  # (Eb, 3) half extents of the box plus d_safe
    flat: np.ndarray  # ((E + Eb) * P,) cell index into the raveled (R, P) count
    shape: tuple[int, int]

    @classmethod
    def find(
        cls,
        pos_enu_m: np.ndarray,
        owner: np.ndarray,
        config: ControlConfig,
        near: tuple[np.ndarray, np.ndarray] | None = None,
        near_boxes: tuple[np.ndarray, np.ndarray] | None = None,
    ) -> PenaltyPairs:
        """Return the pairs within penalty_reach_m of the owners' positions.

        `near` may pass close_pairs(pos_enu_m, r) and `near_boxes` box_pairs(pos_enu_m, boxes,
        r) for any r >= penalty_reach_m (supersets: a pair out of reach is never hit).
        """
        d_safe, reach = config.avoidance.d_safe_m, penalty_reach_m(config)
        size = config.pso.particles
        empty = np.empty(0, dtype=np.intp)
        rows, rel = empty, np.empty((0, 3))
        box_rows = box_idx = empty
        i, j = near if near is not None else close_pairs(pos_enu_m, reach)
        if config.boxes.count:
            box_of, box_idx = (
                near_boxes if near_boxes is not None else box_pairs(pos_enu_m, config.boxes, reach)
            )
        else:
            box_of = empty
        if i.size or box_of.size:
            # rows are owners' indices; owner is ascending, so keeping pairs keeps their order
            row_of = np.full(pos_enu_m.shape[0], -1)
            row_of[owner] = np.arange(owner.size)
        if i.size:
            rows = np.concatenate([row_of[i], row_of[j]])
            me, other = np.concatenate([i, j]), np.concatenate([j, i])
            keep = rows >= 0
            rows, rel = rows[keep], pos_enu_m[me[keep]] - pos_enu_m[other[keep]]
        if box_of.size:
            box_rows = row_of[box_of]
            keep = box_rows >= 0
            box_rows, box_idx = box_rows[keep], box_idx[keep]
        lo, hi = config.boxes.min_enu_m[box_idx], config.boxes.max_enu_m[box_idx]
        all_rows = np.concatenate([rows, box_rows]) if rows.size else box_rows
        return cls(
            rows,
            rel,
            box_rows,
            (lo + hi) / 2 - pos_enu_m[owner[box_rows]],
            (hi - lo) / 2 + d_safe,
            (all_rows[:, None] * size + np.arange(size)).ravel(),
            (owner.size, size),
        )

    def hits(self, step_m: np.ndarray, d_safe_m: float) -> np.ndarray | None:
        """Count, per candidate step s = v dt (R, P, 3), close neighbours plus boxes holding q.

        Returns None when no pair can be hit this step (the common case in open air).
        """
        if self.flat.size == 0:
            return None
        flags = []
        if self.neighbour_rows.size:
            diff = step_m[self.neighbour_rows] + self.neighbour_rel_m[:, None, :]
            flags.append(squared_norms(diff).ravel() < d_safe_m**2)
        if self.box_rows.size:
            off = np.abs(step_m[self.box_rows] - self.box_centre_rel_m[:, None, :])
            flags.append((off <= self.box_half_m[:, None, :]).all(axis=-1).ravel())
        weights = flags[0] if len(flags) == 1 else np.concatenate(flags)
        cells = self.shape[0] * self.shape[1]
        return np.bincount(self.flat, weights=weights, minlength=cells).reshape(self.shape)


def candidate_cost(
    vel_m_s: np.ndarray,
    offset_m: np.ndarray,
    pairs: PenaltyPairs | None,
    config: ControlConfig,
) -> np.ndarray:
    """Score candidates (R, P, 3): |q - target| + penalty per close neighbour and per box.

    offset_m is (p - target)[:, None, :], so q - target = v dt + offset. With penalties (pairs
    not None) a penalty is added for every agent other than the candidate's own strictly within
    d_safe of q = p + v dt and for every box, inflated by d_safe, that holds q.
    """
    step = vel_m_s * config.dt_s
    cost = norms(step + offset_m)
    if pairs is not None:
        hits = pairs.hits(step, config.avoidance.d_safe_m)
        if hits is not None:
            cost += config.pso.collision_penalty * hits
    return cost


def pso_velocities(
    pos_enu_m: np.ndarray,
    target_enu_m: np.ndarray,
    has_target: np.ndarray,
    config: ControlConfig,
    rng: np.random.Generator,
    *,
    near: tuple[np.ndarray, np.ndarray] | None = None,
    near_boxes: tuple[np.ndarray, np.ndarray] | None = None,
) -> np.ndarray:
    """Return the PSO's velocity (N, 3) for every agent; agents without a target get zero.

    Args:
        pos_enu_m: (N, 3) positions of all agents (all of them count as neighbours).
        target_enu_m: (N, 3) current target of each agent (ignored where has_target is False).
        has_target: (N,) bool; False holds the agent (zero velocity, no random draws).
        config: speed limit, period, PSO and avoidance parameters, obstacles.
        rng: the episode's generator.
        near: optional close_pairs(pos_enu_m, r), r >= penalty_reach_m, to reuse.
        near_boxes: optional box_pairs(pos_enu_m, config.boxes, r), r >= penalty_reach_m.
    """
    out = np.zeros((pos_enu_m.shape[0], 3))
    owner = np.flatnonzero(has_target)
    if owner.size == 0:
        return out
    p, tgt = pos_enu_m[owner], target_enu_m[owner]
    pso, v_max = config.pso, config.v_max_m_s
    rows, size = owner.size, pso.particles
    pairs = None
    if config.avoidance.pso_penalties:
        pairs = PenaltyPairs.find(pos_enu_m, owner, config, near, near_boxes)
    offset = (p - tgt)[:, None, :]
    base = target_heading(p, tgt, v_max)
    vel = clamp_speed(base[:, None, :] + rng.normal(0.0, pso.noise_std_m_s, (rows, size, 3)), v_max)
    best_v, best_c = vel.copy(), candidate_cost(vel, offset, pairs, config)
    arange = np.arange(rows)
    g = best_c.argmin(axis=1)
    r = rng.random((pso.iterations, 2, rows, size, 1))
    # w v + a (pbest - v) + b (gbest - v) = (w - a - b) v + a pbest + b gbest, a = c1 r1, b = c2 r2
    a, b = pso.c1 * r[:, 0], pso.c2 * r[:, 1]
    keep = pso.inertia - a - b
    for k in range(pso.iterations):
        g_v = best_v[arange, g][:, None, :]
        vel = clamp_speed(keep[k] * vel + a[k] * best_v + b[k] * g_v, v_max)
        cost = candidate_cost(vel, offset, pairs, config)
        np.copyto(best_v, vel, where=(cost < best_c)[..., None])
        np.minimum(cost, best_c, out=best_c)
        g = best_c.argmin(axis=1)
    out[owner] = best_v[arange, g]
    return out
