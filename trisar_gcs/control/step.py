"""One control step of the whole fleet: PSO output plus repulsion, clamped to v_max.

The paper's two avoidance levels, `repulsion` and `off`, are this step with avoidance as the
scenario writes it or switched off; the episode loop reaches them through the controller
registry (`trisar_gcs.control.registry`), the control benchmark calls `control_step` directly,
so what is measured is what flies. Pure core: numpy only.
"""

from __future__ import annotations

from dataclasses import replace

import numpy as np

from trisar_gcs.control.config import ControlConfig, ControlInput
from trisar_gcs.control.geometry import box_pairs, clamp_speed, close_pairs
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
    near = near_boxes = None
    if avoid.pso_penalties or avoid.repulsion:  # one pair search of each kind serves both
        reach = max(penalty_reach_m(config), avoid.d_safe_m)
        near = close_pairs(pos_enu_m, reach)
        if config.boxes.count:
            near_boxes = box_pairs(pos_enu_m, config.boxes, reach)
    vel = pso_velocities(
        pos_enu_m, target_enu_m, has_target, config, rng, near=near, near_boxes=near_boxes
    )
    if avoid.repulsion:
        push = repulsion_velocities(pos_enu_m, config.boxes, avoid, near, near_boxes)
        vel = clamp_speed(vel + push, config.v_max_m_s)
    return vel


def repulsion_step(
    state: ControlInput, config: ControlConfig, rng: np.random.Generator
) -> np.ndarray:
    """The paper's level: PSO with penalties plus the linear repulsion term, as configured.

    The scenario's AvoidanceParams are flown as written, so a mission file can switch the
    repulsion term or the PSO penalties off alone.
    """
    return control_step(state.pos_enu_m, state.target_enu_m, state.has_target, config, rng)


def off_step(state: ControlInput, config: ControlConfig, rng: np.random.Generator) -> np.ndarray:
    """No collision avoidance: the PSO towards the target, without penalties or repulsion."""
    if config.avoidance.repulsion or config.avoidance.pso_penalties:
        config = replace(
            config, avoidance=replace(config.avoidance, repulsion=False, pso_penalties=False)
        )
    return control_step(state.pos_enu_m, state.target_enu_m, state.has_target, config, rng)
