"""PX4's offboard rules, by sim time: the setpoint stream as proof of life, and the loss failsafe.

PX4 accepts OFFBOARD only once setpoints have streamed at more than 2 Hz for more than 1 s
(docs/vehicle-mavlink.md#velocity-setpoints), and leaves OFFBOARD when no setpoint came for
COM_OF_LOSS_T seconds, running COM_OBL_RC_ACT. Pure: fed setpoint arrival times, asked questions at
a sim time.
"""

from __future__ import annotations

import enum

from trisar_fleet.contract.personality import FlightMode

MIN_STREAM_RATE_HZ = 2.0
MIN_STREAM_DURATION_S = 1.0
DEFAULT_LOSS_TIMEOUT_S = 1.0


class LossAction(enum.IntEnum):
    """COM_OBL_RC_ACT values (PX4 parameter reference); without RC, 0-2 and 5 all hold."""

    POSITION = 0
    ALTITUDE = 1
    MANUAL = 2
    RETURN = 3
    LAND = 4
    HOLD = 5

    @property
    def mode(self) -> FlightMode:
        """Return the flight mode this action switches to."""
        if self is LossAction.RETURN:
            return FlightMode.RTL
        if self is LossAction.LAND:
            return FlightMode.LAND
        return FlightMode.HOLD


class OffboardWatch:
    """Tracks the setpoint stream: since when it has been continuous, and when it last arrived."""

    def __init__(self) -> None:
        self._stream_start_s: float | None = None
        self._last_s: float | None = None

    def setpoint(self, now_s: float) -> None:
        """Record a setpoint arriving at sim time now_s."""
        max_gap_s = 1.0 / MIN_STREAM_RATE_HZ
        if self._last_s is None or now_s - self._last_s > max_gap_s or now_s < self._last_s:
            self._stream_start_s = now_s
        self._last_s = now_s

    def streaming(self, now_s: float) -> bool:
        """Return whether setpoints stream at > 2 Hz and have done so for > 1 s."""
        if self._last_s is None or self._stream_start_s is None:
            return False
        fresh = now_s - self._last_s <= 1.0 / MIN_STREAM_RATE_HZ
        return fresh and self._last_s - self._stream_start_s >= MIN_STREAM_DURATION_S

    def lost(self, now_s: float, timeout_s: float) -> bool:
        """Return whether the last setpoint is older than timeout_s (or none ever came)."""
        return self._last_s is None or now_s - self._last_s > timeout_s

    def reset(self) -> None:
        """Forget the stream (a sim reset moved the clock back)."""
        self._stream_start_s = None
        self._last_s = None
