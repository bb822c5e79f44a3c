"""The per-agent PSO velocity optimiser of the TriSAR paper, vectorised over all agents at once.

Every control step each agent k draws P fresh candidate velocities around its target heading
(base = unit(target - p) * min(v_max, |target - p|) + N(0, sigma^2) per axis, clamped to v_max),
scores them at the projected position q = p + v dt, runs K iterations of
v <- w v + c1 r1 (v_best_m - v) + c2 r2 (v_best_g - v) (r1, r2 ~ U(0, 1), one draw per candidate
and iteration, as the paper's scalar r), and returns the global best found: the lowest-cost
velocity of its own population (bests are per agent, never shared). Arrays are (N, P, 3).

Pure core: numpy/scipy, parameters and an rng; no sockets, no clock.
"""

from __future__ import annotations

import numpy as np

from trisar_gcs.control.config import ControlConfig
from trisar_gcs.control.geometry import clamp_speed, inside_boxes, neighbour_counts, norms


def target_heading(pos_enu_m: np.ndarray, target_enu_m: np.ndarray, v_max_m_s: float) -> np.ndarray:
    """Return base = unit(target - p) * min(v_max, |target - p|), shape (N, 3); 0 at the target."""
    delta = target_enu_m - pos_enu_m
    dist = norms(delta)[:, None]
    return delta / np.maximum(dist, 1e-12) * np.minimum(v_max_m_s, dist)


def candidate_cost(
    vel_m_s: np.ndarray,
    pos_enu_m: np.ndarray,
    target_enu_m: np.ndarray,
    *,
    neighbours_enu_m: np.ndarray,
    owner: np.ndarray,
    config: ControlConfig,
) -> np.ndarray:
    """Score candidates (R, P, 3): |q - target| + penalty per close neighbour and per box.

    q = p + v dt. With avoidance.pso_penalties a penalty is added for every agent other than the
    owner strictly within d_safe of q and for every box, inflated by d_safe, that contains q.
    """
    q = pos_enu_m[:, None, :] + vel_m_s * config.dt_s
    cost = norms(q - target_enu_m[:, None, :])
    d_safe = config.avoidance.d_safe_m
    if config.avoidance.pso_penalties:
        hits = neighbour_counts(q, neighbours_enu_m, owner, d_safe)
        if config.boxes.count:
            hits = hits + inside_boxes(q, config.boxes, d_safe).sum(axis=-1)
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
    n = pos_enu_m.shape[0]
    out = np.zeros((n, 3))
    owner = np.flatnonzero(has_target)
    if owner.size == 0:
        return out
    p, tgt = pos_enu_m[owner], target_enu_m[owner]
    pso, v_max = config.pso, config.v_max_m_s
    rows, size = owner.size, pso.particles

    def score(v: np.ndarray) -> np.ndarray:
        return candidate_cost(v, p, tgt, neighbours_enu_m=pos_enu_m, owner=owner, config=config)

    base = target_heading(p, tgt, v_max)
    noise = rng.normal(0.0, pso.noise_std_m_s, (rows, size, 3))
    vel = clamp_speed(base[:, None, :] + noise, v_max)
    best_v, best_c = vel, score(vel)
    arange = np.arange(rows)
    g = np.argmin(best_c, axis=1)
    for _ in range(pso.iterations):
        r1 = rng.random((rows, size, 1))
        r2 = rng.random((rows, size, 1))
        g_v = best_v[arange, g][:, None, :]
        vel = pso.inertia * vel + pso.c1 * r1 * (best_v - vel) + pso.c2 * r2 * (g_v - vel)
        vel = clamp_speed(vel, v_max)
        cost = score(vel)
        better = cost < best_c
        best_v = np.where(better[..., None], vel, best_v)
        best_c = np.where(better, cost, best_c)
        g = np.argmin(best_c, axis=1)
    out[owner] = best_v[arange, g]
    return out
