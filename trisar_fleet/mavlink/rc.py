"""RC on the wire: RC_CHANNELS_OVERRIDE and MANUAL_CONTROL in, RC_CHANNELS and SERVO_OUTPUT_RAW out.

The vehicle keeps the channels (trisar_fleet/vehicle/rc.py); this module only moves them between
MAVLink fields and the vehicle's calls (docs/manual-flight.md#on-the-wire). RC_CHANNELS reports 16
channels as ArduPilot SITL does (17 and 18 unused), none when the transmitter is off and nothing
overrides; SERVO_OUTPUT_RAW reports the four motors' PWM and 0 for outputs that do not exist.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, Protocol

from trisar_fleet.vehicle.rc import NUM_CHANNELS

REPORTED_CHANNELS = 16
RSSI_UNKNOWN = 255
RSSI_FULL = 254
_UINT16_MAX = 65535
_SERVO_FIELDS = 16


class RcVehicle(Protocol):
    """What the endpoint asks of a vehicle with RC input (trisar_fleet/vehicle/vehicle.py)."""

    def rc_override(self, values: list[int]) -> int: ...
    def manual_control(self, x: float, y: float, z: float, r: float) -> int: ...
    def rc_channels(self) -> list[int]: ...
    def servo_outputs(self) -> list[int]: ...


@dataclass(frozen=True, slots=True)
class RcSnapshot:
    """The channels and motor outputs of one service pass."""

    channels: tuple[int, ...]
    servos: tuple[int, ...]


NO_RC = RcSnapshot((0,) * NUM_CHANNELS, ())


def snapshot(vehicle: RcVehicle) -> RcSnapshot:
    """Return the vehicle's channels and outputs now."""
    return RcSnapshot(tuple(vehicle.rc_channels()), tuple(vehicle.servo_outputs()))


def override_values(msg: Any) -> list[int]:
    """Return RC_CHANNELS_OVERRIDE's chan1..chan18 (a MAVLink 1 frame has only eight)."""
    return [int(getattr(msg, f"chan{i}_raw", 0)) for i in range(1, NUM_CHANNELS + 1)]


def rc_channels(time_boot_ms: int, rc: RcSnapshot) -> tuple[int, ...]:
    """RC_CHANNELS' fields: 16 channels (UINT16_MAX beyond); chancount 0, RSSI 255 without input."""
    raw = list(rc.channels[:REPORTED_CHANNELS])
    live = any(raw)
    values = [v if live else _UINT16_MAX for v in raw]
    values += [_UINT16_MAX] * (NUM_CHANNELS - len(values))
    count = REPORTED_CHANNELS if live else 0
    return (time_boot_ms, count, *values, RSSI_FULL if live else RSSI_UNKNOWN)


def servo_output_raw(time_usec: int, rc: RcSnapshot) -> tuple[int, ...]:
    """SERVO_OUTPUT_RAW's fields, port 0: the motors in ArduCopter's order, 0 for absent ones."""
    servos = list(rc.servos[:_SERVO_FIELDS]) + [0] * (_SERVO_FIELDS - len(rc.servos))
    return (time_usec & 0xFFFFFFFF, 0, *servos)
