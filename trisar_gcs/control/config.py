"""What the controller needs besides state and rng: speed limit, period, parameters, obstacles."""

from __future__ import annotations

from dataclasses import dataclass, field

from trisar_gcs.control.geometry import BoxArrays
from trisar_gcs.control.params import AvoidanceParams, PsoParams


@dataclass(frozen=True, slots=True)
class ControlConfig:
    """Everything the controller needs besides state and rng: limits, period, params, obstacles."""

    v_max_m_s: float
    dt_s: float
    pso: PsoParams = field(default_factory=PsoParams)
    avoidance: AvoidanceParams = field(default_factory=AvoidanceParams)
    boxes: BoxArrays = field(default_factory=lambda: BoxArrays.from_corners([]))

    def __post_init__(self) -> None:
        if self.v_max_m_s <= 0 or self.dt_s <= 0:
            raise ValueError(f"v_max_m_s = {self.v_max_m_s} and dt_s = {self.dt_s} must be > 0")
