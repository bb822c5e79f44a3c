"""What a controller is given every step (`ControlInput`) and for the episode (`ControlConfig`)."""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from trisar_gcs.control.geometry import BoxArrays
from trisar_gcs.control.params import AvoidanceParams, PsoParams


@dataclass(frozen=True, slots=True)
class ControlConfig:
    """Everything a controller needs besides state and rng: limits, period, params, obstacles.

    `pso` is the velocity optimiser's parameters, which every level of the paper flies towards
    the target; `avoidance` the collision-avoidance figures (d_safe, k_rep and switches) as the
    scenario writes them; each controller reads what it needs.
    """

    v_max_m_s: float
    dt_s: float
    pso: PsoParams = field(default_factory=PsoParams)
    avoidance: AvoidanceParams = field(default_factory=AvoidanceParams)
    boxes: BoxArrays = field(default_factory=lambda: BoxArrays.from_corners([]))

    def __post_init__(self) -> None:
        if self.v_max_m_s <= 0 or self.dt_s <= 0:
            raise ValueError(f"v_max_m_s = {self.v_max_m_s} and dt_s = {self.dt_s} must be > 0")


@dataclass(frozen=True, slots=True)
class ControlInput:
    """The live agents' state at one control step, local ENU, SI.

    Every row is a live agent and a neighbour of every other; lost vehicles are left out.

    Attributes:
        pos_enu_m: (N, 3) positions.
        vel_enu_m_s: (N, 3) velocities as the fleet measured them (not the last command).
        target_enu_m: (N, 3) each agent's current target (meaningless where has_target is False).
        has_target: (N,) bool; False holds the agent (no target to fly to).
    """

    pos_enu_m: np.ndarray
    vel_enu_m_s: np.ndarray
    target_enu_m: np.ndarray
    has_target: np.ndarray

    def __post_init__(self) -> None:
        n = self.pos_enu_m.shape[0]
        if any(a.shape != (n, 3) for a in (self.pos_enu_m, self.vel_enu_m_s, self.target_enu_m)):
            raise ValueError("positions, velocities and targets must all be (N, 3)")
        if self.has_target.shape != (n,):
            raise ValueError("has_target must be (N,)")

    @property
    def count(self) -> int:
        """Number of live agents N."""
        return int(self.pos_enu_m.shape[0])
