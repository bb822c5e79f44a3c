"""Where a drone's sim time comes from: the one spelling of the clock mode, end to end.

`lockstep`: the ground station owns the clock and ticks it over Zenoh (experiments, CI; a seed
fixes the episode). `realtime`: the vehicle runs on the wall clock, optionally scaled, as a real
autopilot does. The value is the CLI and record spelling; `str()` gives it, so argparse's
`choices=list(ClockMode)` and `%(default)s` print it.
"""

from __future__ import annotations

import enum


class ClockMode(enum.Enum):
    """Where sim time comes from."""

    REALTIME = "realtime"
    LOCKSTEP = "lockstep"

    def __str__(self) -> str:
        return self.value


DEFAULT_CLOCK = ClockMode.REALTIME  # what a real autopilot imposes; the study asks for lockstep
