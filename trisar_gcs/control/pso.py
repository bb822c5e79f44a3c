"""The per-agent PSO velocity optimiser of the TriSAR paper, for all agents in one compiled call.

Every control step each agent k draws P fresh candidate velocities around its target heading
(base = unit(target - p) * min(v_max, |target - p|) + N(0, sigma^2) per axis, clamped to v_max),
scores them at the projected position q = p + v dt, runs K iterations of
v <- w v + c1 r1 (v_best_m - v) + c2 r2 (v_best_g - v) (r1, r2 ~ U(0, 1), one draw per candidate
and iteration, as the paper's scalar r), and returns the global best found: the lowest-cost
velocity of its own population (bests are per agent, never shared). The loops are compiled
(`kernels.pso`); the draws are made here, all start noises (R, P, 3) of the R agents with a
target, then r1 and r2 of every iteration, agent and particle (K, 2, R, P).

Penalties are only looked for where they can occur: a clamped candidate keeps q within
v_max dt of p, so only neighbours within d_safe + v_max dt and boxes within that reach of p are
checked (found once per step), which keeps a step cheap for any fleet size.

Pure core: numpy, numba, parameters and an rng; no sockets, no clock.
"""

from __future__ import annotations

import numpy as np

from trisar_gcs.control.config import ControlConfig


def penalty_reach_m(config: ControlConfig) -> float:
    """Return d_safe + v_max dt: no neighbour or box farther than this can penalise a candidate."""
    return config.avoidance.d_safe_m + config.v_max_m_s * config.dt_s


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
    from trisar_gcs.control import kernels  # numba, loaded on first use (kernels.py says why)

    owner = np.flatnonzero(has_target)
    if owner.size == 0:
        return np.zeros((pos_enu_m.shape[0], 3))
    pso, avoid, boxes = config.pso, config.avoidance, config.boxes
    shape = (owner.size, pso.particles)
    noise = rng.normal(0.0, pso.noise_std_m_s, (*shape, 3))
    r = rng.random((pso.iterations, 2, *shape, 1))
    return kernels.pso(
        kernels.frozen(pos_enu_m),
        kernels.frozen(target_enu_m),
        owner,
        noise,
        r,
        kernels.frozen(boxes.min_enu_m),
        kernels.frozen(boxes.max_enu_m),
        float(config.v_max_m_s),
        float(config.dt_s),
        float(pso.inertia),
        float(pso.c1),
        float(pso.c2),
        float(pso.collision_penalty),
        float(avoid.d_safe_m),
        float(penalty_reach_m(config)),
        bool(avoid.pso_penalties),
    )
