"""How one direction of a vehicle's MAVLink radio is impaired: the setting, parsed once.

`--link-up` / `--link-down SPEC` (docs/trust.md) parse into a LinkImpairment here; the drone's
radio (trisar_fleet/mavlink/impairment.py) applies it. Pure.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

_FIELDS = {"loss": "loss", "latency_ms": "latency_s", "jitter_ms": "jitter_s", "baud": "baud"}


@dataclass(frozen=True, slots=True)
class LinkImpairment:
    """What one direction of the radio does: loss probability, delay, jitter, baud (0: no cap)."""

    loss: float = 0.0
    latency_s: float = 0.0
    jitter_s: float = 0.0
    baud: float = 0.0

    def __post_init__(self) -> None:
        if not 0.0 <= self.loss <= 1.0:
            raise ValueError(f"loss = {self.loss} must be in [0, 1]")
        for name in ("latency_s", "jitter_s", "baud"):
            value = getattr(self, name)
            if not (math.isfinite(value) and value >= 0.0):
                raise ValueError(f"{name} = {value} must be finite and >= 0")

    @property
    def active(self) -> bool:
        """Return True when this direction is not a perfect link."""
        return any((self.loss, self.latency_s, self.jitter_s, self.baud))

    @classmethod
    def parse(cls, text: str) -> LinkImpairment:
        """Parse 'loss=0.1,latency_ms=100,jitter_ms=20,baud=57600' (any subset, any order)."""
        values: dict[str, float] = {}
        for item in filter(None, (part.strip() for part in text.split(","))):
            key, sep, raw = item.partition("=")
            if not sep or key not in _FIELDS:
                raise ValueError(f"{item!r} is not one of {', '.join(k + '=' for k in _FIELDS)}")
            try:
                value = float(raw)
            except ValueError:
                raise ValueError(f"{key} = {raw!r} is not a number") from None
            values[_FIELDS[key]] = value / 1000.0 if key.endswith("_ms") else value
        return cls(**values)

    def render(self) -> str:
        """Return the text `parse` reads back to this impairment."""
        return (
            f"loss={self.loss!r},latency_ms={self.latency_s * 1000.0!r},"
            f"jitter_ms={self.jitter_s * 1000.0!r},baud={self.baud!r}"
        )

    def as_dict(self) -> dict[str, float]:
        """Return the settings for records, in the units of the option."""
        return {
            "loss": self.loss,
            "latency_ms": self.latency_s * 1000.0,
            "jitter_ms": self.jitter_s * 1000.0,
            "baud": self.baud,
        }


PERFECT_LINK = LinkImpairment()


PERFECT_LINK = LinkImpairment()
