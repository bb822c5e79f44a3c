"""Which telemetry message is due when, by sim time; changed by SET_MESSAGE_INTERVAL and streams.

Pure: message ids are plain integers (MAVLink message ids), times are sim seconds. Rates follow
PX4's GCS-link defaults (docs/vehicle-mavlink.md#telemetry-streams) scaled so a hovering drone costs
little CPU. REQUEST_DATA_STREAM groups follow ArduPilot's stream groups (GCS_MAVLink streams).
"""

from __future__ import annotations

import math
from collections.abc import Iterable
from dataclasses import dataclass

HEARTBEAT = 0
SYS_STATUS = 1
GPS_RAW_INT = 24
ATTITUDE = 30
SERVO_OUTPUT_RAW = 36
ATTITUDE_QUATERNION = 31
LOCAL_POSITION_NED = 32
GLOBAL_POSITION_INT = 33
NAV_CONTROLLER_OUTPUT = 62
RC_CHANNELS = 65
VFR_HUD = 74
POSITION_TARGET_LOCAL_NED = 85
POSITION_TARGET_GLOBAL_INT = 87
MISSION_CURRENT = 42
EKF_STATUS_REPORT = 193
BATTERY_STATUS = 147
AUTOPILOT_VERSION = 148
HOME_POSITION = 242
EXTENDED_SYS_STATE = 245

DEFAULT_RATES_HZ: dict[int, float] = {
    HEARTBEAT: 1.0,
    SYS_STATUS: 1.0,
    GLOBAL_POSITION_INT: 5.0,
    LOCAL_POSITION_NED: 5.0,
    ATTITUDE: 5.0,
    ATTITUDE_QUATERNION: 5.0,
    GPS_RAW_INT: 2.0,
    EXTENDED_SYS_STATE: 2.0,
    HOME_POSITION: 0.5,
    BATTERY_STATUS: 0.5,
    VFR_HUD: 2.0,
    POSITION_TARGET_LOCAL_NED: 2.0,
    POSITION_TARGET_GLOBAL_INT: 2.0,
    MISSION_CURRENT: 1.0,
    RC_CHANNELS: 2.0,  # PX4's GCS link: 5 Hz; ArduPilot's RC_CHAN stream group
    SERVO_OUTPUT_RAW: 1.0,
}
ARDUCOPTER_RATES_HZ: dict[int, float] = {
    **DEFAULT_RATES_HZ,
    EKF_STATUS_REPORT: 1.0,  # DroneKit's is_armable and ekf_ok read it
    NAV_CONTROLLER_OUTPUT: 2.0,
}
"""ArduCopter also streams its EKF and navigation-controller reports (PX4 has neither)."""
MAX_RATE_HZ = 50.0

STREAM_ALL = 0
STREAM_GROUPS: dict[int, tuple[int, ...]] = {
    2: (  # EXTENDED_STATUS
        SYS_STATUS,
        GPS_RAW_INT,
        POSITION_TARGET_LOCAL_NED,
        POSITION_TARGET_GLOBAL_INT,
        MISSION_CURRENT,
        NAV_CONTROLLER_OUTPUT,
    ),
    3: (RC_CHANNELS, SERVO_OUTPUT_RAW),  # RC_CHANNELS
    6: (GLOBAL_POSITION_INT, LOCAL_POSITION_NED),  # POSITION
    10: (ATTITUDE, ATTITUDE_QUATERNION),  # EXTRA1
    11: (VFR_HUD,),  # EXTRA2
    12: (BATTERY_STATUS, EXTENDED_SYS_STATE, HOME_POSITION, EKF_STATUS_REPORT),  # EXTRA3
}


@dataclass(frozen=True, slots=True)
class IntervalChange:
    """The outcome of an interval request: accepted or not, and why not."""

    accepted: bool
    reason: str = ""


class TelemetrySchedule:
    """Per-message intervals and next due sim times; heartbeat stays at 1 Hz."""

    def __init__(self, rates_hz: dict[int, float] | None = None) -> None:
        self._defaults = dict(DEFAULT_RATES_HZ if rates_hz is None else rates_hz)
        self._interval_s: dict[int, float] = {
            m: 1.0 / r for m, r in self._defaults.items() if r > 0.0
        }
        self._next_s: dict[int, float] = dict.fromkeys(self._interval_s, 0.0)
        self._first_s = 0.0  # no stream is due before this: most passes send nothing

    def supports(self, msg_id: int) -> bool:
        """Return whether this message is one the vehicle can stream."""
        return msg_id in self._defaults

    def interval_s(self, msg_id: int) -> float | None:
        """Return the current interval of a message, or None when it is off."""
        return self._interval_s.get(msg_id)

    def set_interval_us(self, msg_id: int, interval_us: float, now_s: float) -> IntervalChange:
        """Apply MAV_CMD_SET_MESSAGE_INTERVAL: -1 off, 0 default, > 0 microseconds."""
        if not self.supports(msg_id):
            return IntervalChange(False, f"message {msg_id} is not streamed by this vehicle")
        if msg_id == HEARTBEAT:
            return IntervalChange(False, "HEARTBEAT stays at 1 Hz")
        if not math.isfinite(interval_us):
            return IntervalChange(False, "interval is not a number")
        if interval_us == -1:
            self._stop(msg_id)
        elif interval_us == 0:
            self._set_rate(msg_id, self._defaults[msg_id], now_s)
        elif interval_us > 0:
            self._set_rate(msg_id, 1e6 / interval_us, now_s)
        else:
            return IntervalChange(False, f"interval {interval_us:g} us is negative")
        return IntervalChange(True)

    def set_stream(self, stream_id: int, rate_hz: float, start: bool, now_s: float) -> bool:
        """Apply REQUEST_DATA_STREAM; return False for a stream id it does not know."""
        if stream_id == STREAM_ALL:
            members: Iterable[int] = (m for g in STREAM_GROUPS.values() for m in g)
        elif stream_id in STREAM_GROUPS:
            members = STREAM_GROUPS[stream_id]
        else:
            return False
        for msg_id in members:
            if not self.supports(msg_id):  # a group member this personality does not send
                continue
            if start and rate_hz > 0:
                self._set_rate(msg_id, rate_hz, now_s)
            else:
                self._stop(msg_id)
        return True

    def due(self, now_s: float) -> list[int]:
        """Return the messages due at now_s and book their next time (no catch-up bursts)."""
        out: list[int] = []
        if now_s + 1e-9 < self._first_s:
            return out
        for msg_id, next_s in self._next_s.items():
            if now_s + 1e-9 >= next_s:
                out.append(msg_id)
                interval = self._interval_s[msg_id]
                following = next_s + interval
                self._next_s[msg_id] = following if following > now_s else now_s + interval
        self._first_s = min(self._next_s.values(), default=math.inf)
        return out

    def restart(self, now_s: float) -> None:
        """Make every stream due at now_s (after a sim reset moved the clock back)."""
        for msg_id in self._next_s:
            self._next_s[msg_id] = now_s
        self._first_s = now_s

    def _set_rate(self, msg_id: int, rate_hz: float, now_s: float) -> None:
        interval = 1.0 / min(rate_hz, MAX_RATE_HZ)
        self._interval_s[msg_id] = interval
        self._next_s[msg_id] = min(self._next_s.get(msg_id, now_s), now_s + interval)
        self._first_s = min(self._first_s, self._next_s[msg_id])

    def _stop(self, msg_id: int) -> None:
        if msg_id == HEARTBEAT:
            return
        self._interval_s.pop(msg_id, None)
        self._next_s.pop(msg_id, None)
