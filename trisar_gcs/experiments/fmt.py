"""Number formatting shared by the report and its reading: NaN prints as "not defined"."""

from __future__ import annotations

import math

ND = "not defined"


def num(x: float, digits: int = 2) -> str:
    """Format a figure, or "not defined" for NaN; infinities as +-inf."""
    if math.isnan(x):
        return ND
    if math.isinf(x):
        return "inf" if x > 0 else "-inf"
    return f"{x:.{digits}f}"


def pval(p: float) -> str:
    """Format a p-value: 3 decimals, scientific below 0.001."""
    if math.isnan(p):
        return ND
    return f"{p:.2e}" if p < 1e-3 else f"{p:.3f}"
