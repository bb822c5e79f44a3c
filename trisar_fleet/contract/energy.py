"""The paper's energy model: battery percentage drained per control step.

dE = (P_hover + C_drag * |v|^3 + C_mass * |a|) * dt, in battery percentage points (TriSAR paper,
energy model). Every vehicle's battery, simulated or kinematic, drains by this one function.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

DEFAULT_P_HOVER_PCT_S = 0.28
DEFAULT_C_DRAG = 7e-5
DEFAULT_C_MASS = 0.05


@dataclass(frozen=True, slots=True)
class EnergyModel:
    """Coefficients of the drain; units make dE come out in percentage points."""

    p_hover_pct_s: float = DEFAULT_P_HOVER_PCT_S
    c_drag: float = DEFAULT_C_DRAG
    c_mass: float = DEFAULT_C_MASS

    def __post_init__(self) -> None:
        for name in ("p_hover_pct_s", "c_drag", "c_mass"):
            value = getattr(self, name)
            if not (math.isfinite(value) and value >= 0.0):
                raise ValueError(f"energy {name} = {value} must be finite and >= 0")

    def drain_pct(self, speed_m_s: float, accel_m_s2: float, dt_s: float) -> float:
        """Return the percentage points drained over dt_s at this speed and acceleration."""
        return (self.p_hover_pct_s + self.c_drag * speed_m_s**3 + self.c_mass * accel_m_s2) * dt_s
