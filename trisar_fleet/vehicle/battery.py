"""The battery: the paper's energy model driven by the FDM's own speed and acceleration.

Pure: the caller passes |v| and |a| of the FDM each control period; the drain formula is the
contract's `EnergyModel.drain_pct`, never rewritten here. The pack drains only while armed
(motors stopped draw nothing in this model).
"""

from __future__ import annotations

import math

from trisar_fleet.contract.energy import EnergyModel


class Battery:
    """State of charge in percent, in [0, 100]."""

    def __init__(self, model: EnergyModel | None = None, pct: float = 100.0) -> None:
        self.model = model if model is not None else EnergyModel()
        self.pct = 100.0
        self.reset(pct)

    def reset(self, pct: float) -> None:
        """Set the charge; raise ValueError outside [0, 100]."""
        if not (math.isfinite(pct) and 0.0 <= pct <= 100.0):
            raise ValueError(f"battery_pct = {pct} is outside [0, 100]")
        self.pct = pct

    def drain(self, speed_m_s: float, accel_m_s2: float, dt_s: float) -> float:
        """Drain one period at this speed and acceleration; return the new charge."""
        pct = self.pct - self.model.drain_pct(speed_m_s, accel_m_s2, dt_s)
        self.pct = pct if pct > 0.0 else 0.0  # max(0.0, pct), without the builtin's call
        return self.pct
