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
from trisar_gcs.control.geometry import clamp_speed, close_pairs, inside_boxes, norms


def target_heading(pos_enu_m: np.ndarray, target_enu_m: np.ndarray, v_max_m_s: float) -> np.ndarray:
    """Return base = unit(target - p) * min(v_max, |target - p|), shape (N, 3); 0 at the target."""
    delta = target_enu_m - pos_enu_m
    dist = norms(delta)[:, None]
    return delta / np.maximum(dist, 1e-12) * np.minimum(v_max_m_s, dist)


@dataclass(frozen=True, slots=True)
class PenaltyPairs:
    """Who can be penalised this step: (row, neighbour index) and (row, box index) pairs.

    Rows index the optimised agents (pos_enu_m[owner]); neighbours index all agents.
    """

    rows: np.ndarray
    neighbours_enu_m: np.ndarray  # (E, 3) position of each pair's neighbour
    box_rows: np.ndarray
    box_lo_enu_m: np.ndarray  # (Eb, 3) inflated box corners of each (row, box) pair
    box_hi_enu_m: np.ndarray

    @classmethod
    def find(cls, pos_enu_m: np.ndarray, owner: np.ndarray, config: ControlConfig) -> PenaltyPairs:
        """Return the pairs within d_safe + v_max dt of the owners' positions."""
        d_safe = config.avoidance.d_safe_m
        reach = d_safe + config.v_max_m_s * config.dt_s
        row_of = np.full(pos_enu_m.shape[0], -1)
        row_of[owner] = np.arange(owner.size)
        i, j = close_pairs(pos_enu_m, reach)
        rows = np.concatenate([row_of[i], row_of[j]])
        other = np.concatenate([j, i])
        keep = rows >= 0
        box_rows = box_idx = np.empty(0, dtype=np.intp)
        if config.boxes.count:
            box_rows, box_idx = np.nonzero(inside_boxes(pos_enu_m[owner], config.boxes, reach))
        return cls(
            rows[keep],
            pos_enu_m[other[keep]],
            box_rows,
            config.boxes.min_enu_m[box_idx] - d_safe,
            config.boxes.max_enu_m[box_idx] + d_safe,
        )

    def hits(self, q_enu_m: np.ndarray, d_safe_m: float) -> np.ndarray | None:
        """Count, per candidate (R, P), close neighbours plus inflated boxes containing q."""
        if self.rows.size == 0 and self.box_rows.size == 0:
            return None
        count = np.zeros(q_enu_m.shape[:2])
        if self.rows.size:
            diff = q_enu_m[self.rows] - self.neighbours_enu_m[:, None, :]
            np.add.at(count, self.rows, np.einsum("epk,epk->ep", diff, diff) < d_safe_m**2)
        if self.box_rows.size:
            q = q_enu_m[self.box_rows]
            lo, hi = self.box_lo_enu_m[:, None, :], self.box_hi_enu_m[:, None, :]
            np.add.at(count, self.box_rows, np.all((q >= lo) & (q <= hi), axis=-1))
        return count


def candidate_cost(
    vel_m_s: np.ndarray,
    pos_enu_m: np.ndarray,
    target_enu_m: np.ndarray,
    pairs: PenaltyPairs | None,
    config: ControlConfig,
) -> np.ndarray:
    """Score candidates (R, P, 3): |q - target| + penalty per close neighbour and per box.

    q = p + v dt. With penalties (pairs not None) a penalty is added for every agent other than
    the candidate's own strictly within d_safe of q and every box, inflated by d_safe, holding q.
    """
    q = pos_enu_m[:, None, :] + vel_m_s * config.dt_s
    cost = norms(q - target_enu_m[:, None, :])
    if pairs is not None:
        hits = pairs.hits(q, config.avoidance.d_safe_m)
        if hits is not None:
            cost = cost + config.pso.collision_penalty * hits
    return cost


def pso_velocities(
    pos_enu_m: np.ndarray,
    target_enu_m: np.ndarray,
    has_target: np.ndarray,
    config: ControlConfig,
    rng: np.random.Generator,
) -> np.ndarray:
    """Return the PSO's velocity (N, 3) for every agent; agents without a target get zero.

    Args:
        pos_enu_m: (N, 3) positions of all agents (all of them count as neighbours).
        target_enu_m: (N, 3) current target of each agent (ignored where has_target is False).
        has_target: (N,) bool; False holds the agent (zero velocity, no random draws).
        config: speed limit, period, PSO and avoidance parameters, obstacles.
        rng: the episode's generator.
    """
    out = np.zeros((pos_enu_m.shape[0], 3))
    owner = np.flatnonzero(has_target)
    if owner.size == 0:
        return out
    p, tgt = pos_enu_m[owner], target_enu_m[owner]
    pso, v_max = config.pso, config.v_max_m_s
    rows, size = owner.size, pso.particles
    pairs = PenaltyPairs.find(pos_enu_m, owner, config) if config.avoidance.pso_penalties else None
    base = target_heading(p, tgt, v_max)
    vel = clamp_speed(base[:, None, :] + rng.normal(0.0, pso.noise_std_m_s, (rows, size, 3)), v_max)
    best_v, best_c = vel, candidate_cost(vel, p, tgt, pairs, config)
    arange = np.arange(rows)
    g = np.argmin(best_c, axis=1)
    r = rng.random((pso.iterations, 2, rows, size, 1))
    for k in range(pso.iterations):
        g_v = best_v[arange, g][:, None, :]
        vel = pso.inertia * vel + pso.c1 * r[k, 0] * (best_v - vel) + pso.c2 * r[k, 1] * (g_v - vel)
        vel = clamp_speed(vel, v_max)
        cost = candidate_cost(vel, p, tgt, pairs, config)
        better = (cost < best_c)[..., None]
        best_v = np.where(better, vel, best_v)
        best_c = np.minimum(cost, best_c)
        g = np.argmin(best_c, axis=1)
    out[owner] = best_v[arange, g]
    return out
