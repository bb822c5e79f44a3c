"""The vehicle's RC input: a simulated transmitter, ground-station overrides, and the sticks.

Pure and stepped in sim time. Channels are PWM microseconds as a receiver reports them. Where a
channel's value comes from, per channel, in order (docs/manual-flight.md#rc-input):

1. an override (RC_CHANNELS_OVERRIDE, or MANUAL_CONTROL mapped onto the RCMAP channels), until
   it is released or older than the override timeout (ArduCopter `RC_OVERRIDE_TIME`, PX4
   `COM_RC_LOSS_T`);
2. the simulated transmitter, as ArduPilot SITL's: sticks centred at 1500, throttle low at 1000
   on ArduCopter and centred on PX4 (whose sticks are sprung); `SIM_RC_FAIL` 1 switches it off
   (no pulses) and 2 holds its throttle at 950, below `FS_THR_VALUE`.

`sticks()` turns the channels into normalised sticks through RCMAP_* and RCn_MIN/MAX/TRIM/DZ the
way ArduPilot's RC_Channel does: roll, pitch, yaw in [-1, 1] with the deadzone around the trim,
throttle in [0, 1] with its deadzone at the bottom. Pitch is +1 with the stick pulled back (nose
up, high PWM), as on ArduPilot's channel 2.
"""

from __future__ import annotations

import enum
import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass

NUM_CHANNELS = 18  # RC_CHANNELS and RC_CHANNELS_OVERRIDE carry 18
NUM_CONFIGURED = 8  # channels with RCn_MIN/MAX/TRIM/DZ parameters
PWM_NEUTRAL = 1500
PWM_LOW = 1000
PWM_FAILSAFE_LOW = 950  # SIM_RC_FAIL 2: ArduPilot SITL's throttle for a receiver in failsafe
UINT16_MAX = 65535
RELEASE_HIGH = UINT16_MAX - 1  # channels 9-18: release back to the radio
INT16_MAX = 32767  # MANUAL_CONTROL: this axis is not given
AXES = ("roll", "pitch", "throttle", "yaw")


class RcStyle(enum.Enum):
    """Whose rules the RC input follows: the personality's."""

    ARDUPILOT = "ardupilot"
    PX4 = "px4"


class TransmitterFault(enum.IntEnum):
    """SIM_RC_FAIL values (ArduPilot SITL): what the simulated transmitter sends."""

    NONE = 0
    NO_PULSES = 1
    THROTTLE_LOW = 2


@dataclass(frozen=True, slots=True)
class Sticks:
    """Normalised sticks: roll (right +), pitch (back, nose up +), yaw (right +), throttle 0..1."""

    roll: float
    pitch: float
    yaw: float
    throttle: float

    @property
    def centred(self) -> bool:
        """Return whether roll, pitch and yaw are inside their deadzones."""
        return self.roll == 0.0 and self.pitch == 0.0 and self.yaw == 0.0


NEUTRAL_STICKS = Sticks(0.0, 0.0, 0.0, 0.5)


def stick_from_pwm(pwm: float, lo: float, hi: float, trim: float, dz: float) -> float:
    """Return a centred stick in [-1, 1]: 0 within dz of trim, linear out to lo and hi."""
    top, bottom = trim + dz, trim - dz
    if pwm > top and hi > top:
        return min((pwm - top) / (hi - top), 1.0)
    if pwm < bottom and bottom > lo:
        return max((pwm - bottom) / (bottom - lo), -1.0)
    return 0.0


def throttle_from_pwm(pwm: float, lo: float, hi: float, dz: float) -> float:
    """Return the throttle in [0, 1]: 0 up to lo + dz, linear to hi."""
    bottom = lo + dz
    if hi <= bottom:
        return 0.0
    return min(max((pwm - bottom) / (hi - bottom), 0.0), 1.0)


def channel_param(channel: int, what: str) -> str:
    """Return the name of channel `channel`'s (1-based) parameter: RC3_MIN, RC1_DZ ..."""
    return f"RC{channel}_{what}"


def sticks_from_channels(channels: Sequence[int], params: Mapping[str, float]) -> Sticks | None:
    """Return the sticks the channels stand for, or None when a mapped channel has no value."""
    values: dict[str, float] = {}
    for axis in AXES:
        ch = int(params[f"RCMAP_{axis.upper()}"])
        pwm = channels[ch - 1]
        if pwm == 0:
            return None
        lo, hi = params[channel_param(ch, "MIN")], params[channel_param(ch, "MAX")]
        dz = params[channel_param(ch, "DZ")]
        if axis == "throttle":
            values[axis] = throttle_from_pwm(pwm, lo, hi, dz)
        else:
            values[axis] = stick_from_pwm(pwm, lo, hi, params[channel_param(ch, "TRIM")], dz)
    return Sticks(values["roll"], values["pitch"], values["yaw"], values["throttle"])


def manual_control_pwm(axis: str, value: float) -> int | None:
    """Return the PWM a MANUAL_CONTROL axis stands for (x, y, r in -1000..1000, z 0..1000).

    As ArduPilot maps it: y roll, x pitch (forward = nose down = low PWM), z throttle, r yaw.
    INT16_MAX (the axis is not given) and non-numbers give None.
    """
    if not math.isfinite(value) or value == INT16_MAX:
        return None
    if axis == "throttle":
        return PWM_LOW + round(min(max(value, 0.0), 1000.0))
    v = min(max(value, -1000.0), 1000.0)
    return PWM_NEUTRAL + round((-v if axis == "pitch" else v) / 2.0)


class RcInput:
    """The channels of one vehicle: overrides over the simulated transmitter (module doc)."""

    def __init__(self, style: RcStyle = RcStyle.ARDUPILOT) -> None:
        self.style = style
        self.reset()

    def reset(self) -> None:
        """Forget every override, as after a reboot."""
        self._override: list[int] = [0] * NUM_CHANNELS
        self._override_s: list[float] = [-math.inf] * NUM_CHANNELS
        self.last_input_s: float | None = None  # the last override or MANUAL_CONTROL taken
        self.active = 0  # channels holding an override now: none means the transmitter alone
        self.version = 0  # counts changes, so a reader can cache the transmitter's channels

    # ----- input -------------------------------------------------------------------------------
    def override(self, values: Sequence[int], now_s: float) -> int:
        """Apply RC_CHANNELS_OVERRIDE's chan1..chan18 values; return how many channels it set.

        Per the MAVLink spec: channels 1-8 take 0 as "release" and UINT16_MAX as "ignore";
        channels 9-18 take 0 or UINT16_MAX as "ignore" and UINT16_MAX - 1 as "release".
        """
        taken = 0
        for i, raw in enumerate(values[:NUM_CHANNELS]):
            value = int(raw)
            if i < 8:
                if value == UINT16_MAX:
                    continue
                if value == 0:
                    self._release(i)
                    continue
            else:
                if value in (0, UINT16_MAX):
                    continue
                if value == RELEASE_HIGH:
                    self._release(i)
                    continue
            self._set(i, value, now_s)
            taken += 1
        if taken:
            self.last_input_s = now_s
        return taken

    def manual_control(
        self, axes: Mapping[str, float], channel_of: Mapping[str, int], now_s: float
    ) -> int:
        """Apply MANUAL_CONTROL (axis name -> raw value) on the RCMAP channels; return how many."""
        taken = 0
        for axis, value in axes.items():
            pwm = manual_control_pwm(axis, value)
            if pwm is None:
                continue
            self._set(channel_of[axis] - 1, pwm, now_s)
            taken += 1
        if taken:
            self.last_input_s = now_s
        return taken

    def _set(self, i: int, pwm: int, now_s: float) -> None:
        self.active += self._override[i] == 0
        self._override[i] = pwm
        self._override_s[i] = now_s
        self.version += 1

    def _release(self, i: int) -> None:
        self.active -= self._override[i] != 0
        self._override[i] = 0
        self._override_s[i] = -math.inf
        self.version += 1

    # ----- output ------------------------------------------------------------------------------
    def overridden(self, i: int, now_s: float, timeout_s: float) -> bool:
        """Return whether channel i (0-based) is held by a live override."""
        if self._override[i] == 0:
            return False
        return timeout_s < 0.0 or now_s - self._override_s[i] <= timeout_s

    def transmitter(self, fault: TransmitterFault, throttle_channel: int) -> list[int]:
        """Return what the simulated transmitter sends: all 0 when it is off."""
        if fault is TransmitterFault.NO_PULSES:
            return [0] * NUM_CHANNELS
        out = [PWM_NEUTRAL] * NUM_CHANNELS
        if fault is TransmitterFault.THROTTLE_LOW:
            out[throttle_channel - 1] = PWM_FAILSAFE_LOW
        elif self.style is RcStyle.ARDUPILOT:
            out[throttle_channel - 1] = PWM_LOW
        return out

    def channels(
        self, now_s: float, timeout_s: float, fault: TransmitterFault, throttle_channel: int
    ) -> list[int]:
        """Return every channel's PWM now (0: no value), overrides over the transmitter."""
        out = self.transmitter(fault, throttle_channel)
        if not self.active or (timeout_s == 0.0 and self.style is RcStyle.ARDUPILOT):
            return out  # RC_OVERRIDE_TIME 0: overrides are off
        for i in range(NUM_CHANNELS):
            if self.overridden(i, now_s, timeout_s):
                out[i] = self._override[i]
            elif self._override[i]:
                self._release(i)  # lapsed: gone until the next override, as ArduPilot's
        return out

    def input_lost(self, now_s: float, timeout_s: float) -> bool:
        """Return whether ground-station sticks were flying and stopped for timeout_s."""
        if self.last_input_s is None or timeout_s < 0.0:
            return False
        return now_s - self.last_input_s > timeout_s
