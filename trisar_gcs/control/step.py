"""One control step of the whole fleet: PSO output plus repulsion, clamped to v_max.

The paper's two avoidance levels, `repulsion` and `off`, are this step with avoidance as the
scenario writes it or switched off; the episode loop reaches them through the controller
registry (`trisar_gcs.control.registry`), the control benchmark calls `control_step` directly,
so what is measured is what flies. Pure core: numpy, and the compiled loops of `kernels.py`.
"""

from __future__ import annotations

from dataclasses import replace

import numpy as np

from trisar_gcs.control.config import ControlConfig, ControlInput
from trisar_gcs.control.geometry import box_pairs, clamp_speed, close_pairs
from trisar_gcs.control.pso import pso_velocities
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
    vel = pso_velocities(pos_enu_m, target_enu_m, has_target, config, rng)
    if config.avoidance.repulsion:
        push = repulsion_velocities(pos_enu_m, config.boxes, config.avoidance)
        vel = clamp_speed(vel + push, config.v_max_m_s)
    return vel


def warm_up(config: ControlConfig) -> None:
    """Compile or load the control step's loops (`kernels.py`) before an episode's clock runs.

    Two agents a metre apart, one with a target, flown with `config` (its boxes are the arrays
    every step passes) and a generator of its own: the episode's draws are not touched. The
    first run after an install compiles for some seconds; later ones load the cache.
    """
    pos = np.array([[0.0, 0.0, 10.0], [1.0, 0.0, 10.0]])
    control_step(pos, pos + 5.0, np.array([True, False]), config, np.random.default_rng(0))
    close_pairs(pos, 1.0)
    if config.boxes.count:
        box_pairs(pos, config.boxes, 1.0)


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
