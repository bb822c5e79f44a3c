"""The vehicle's two fixed rates: its autopilot's control period and the physics inside it.

The autopilot closes its outer loops at CONTROL_HZ; JSBSim steps the physics, with the model's
rate loop, mixer and motor lag, a whole number of times per control period. The default 200 Hz
is four steps a period. Half of it (`--physics-hz 100`) halves JSBSim's share of a drone's CPU,
at a cost in fidelity the docs measure (docs/scaling.md#physics-rate); lockstep episodes at
different rates are different episodes, so the record keeps a rate other than the default.
"""

from __future__ import annotations

import math

CONTROL_HZ = 50.0
DEFAULT_PHYSICS_HZ = 200.0
PHYSICS_HZ_MIN = 50.0
PHYSICS_HZ_MAX = 2000.0


def whole_multiple(physics_hz: float, control_hz: float) -> bool:
    """True when physics_hz is control_hz times a whole number >= 1 (steps per period)."""
    steps = physics_hz / control_hz
    return math.isfinite(steps) and steps >= 1.0 and abs(steps - round(steps)) < 1e-9


def check_physics_hz(hz: float) -> float:
    """Return hz as a float; ValueError unless a whole multiple of CONTROL_HZ within range."""
    if not (PHYSICS_HZ_MIN <= hz <= PHYSICS_HZ_MAX and whole_multiple(hz, CONTROL_HZ)):
        raise ValueError(
            f"physics rate {hz:g} Hz must be a whole multiple of the {CONTROL_HZ:g} Hz control "
            f"rate, from {PHYSICS_HZ_MIN:g} to {PHYSICS_HZ_MAX:g} Hz"
        )
    return float(hz)
