"""One control step of the whole fleet: PSO output plus repulsion, clamped to v_max.

The episode loop and the control benchmark both call `control_step`, so what is measured is what
flies. Pure core: numpy only.
"""

from __future__ import annotations

import numpy as np

from trisar_gcs.control.config import ControlConfig
from trisar_gcs.control.geometry import clamp_speed, close_pairs
from trisar_gcs.control.pso import penalty_reach_m, pso_velocities
from trisar_gcs.control.repulsion import repulsion_velocities


def control_step(
    pos_enu_m: np.ndarray,
    target_enu_m: np.ndarray,
    has_target: np.ndarray,
    config: ControlConfig,
    rng: np.random.Generator,
) -> np.ndarray:
    """Return the commanded velocity (N, 3), ENU m/s, of every agent.

    Agents without a target hold (zero PSO output) but are still pushed by repulsion when it is
    on. Pass only live agents: every row is a neighbour of every other.
    """
    avoid = config.avoidance
    near = None
    if avoid.pso_penalties or avoid.repulsion:  # one pair search serves both
        near = close_pairs(pos_enu_m, max(penalty_reach_m(config), avoid.d_safe_m))
    vel = pso_velocities(pos_enu_m, target_enu_m, has_target, config, rng, near=near)
    if avoid.repulsion:
        push = repulsion_velocities(pos_enu_m, config.boxes, avoid, near)
        vel = clamp_speed(vel + push, config.v_max_m_s)
    return vel
