"""The RC and manual-flight rows of the parameter table (docs/manual-flight.md#parameters).

Plain rows (name, kind, default, min, max, unit, doc) that `params.PARAM_SPECS` turns into specs,
so this module needs nothing from it. Names are ArduPilot's (RCn_*, RCMAP_*, RC_OVERRIDE_TIME,
FS_THR_*, SIM_RC_FAIL) and PX4's (COM_RC_LOSS_T, NAV_RCL_ACT); PX4's RC_MAP_* are aliases.
"""

from __future__ import annotations

from trisar_fleet.vehicle.rc import NUM_CONFIGURED, channel_param

ParamRow = tuple[str, type, float, float, float, str, str]

_STICK_DZ = {1: 20, 2: 20, 3: 30, 4: 20}  # ArduCopter's default deadzones of its four sticks


def _channel_rows(ch: int) -> list[ParamRow]:
    return [
        (channel_param(ch, "MIN"), int, 1000, 800, 2200, "PWM", f"channel {ch} lowest PWM"),
        (channel_param(ch, "MAX"), int, 2000, 800, 2200, "PWM", f"channel {ch} highest PWM"),
        (channel_param(ch, "TRIM"), int, 1500, 800, 2200, "PWM", f"channel {ch} centre PWM"),
        (
            channel_param(ch, "DZ"),
            int,
            _STICK_DZ.get(ch, 0),
            0,
            200,
            "PWM",
            f"channel {ch} deadzone about the trim (throttle: above the minimum)",
        ),
    ]


RC_PARAM_ROWS: tuple[ParamRow, ...] = (
    *(row for ch in range(1, NUM_CONFIGURED + 1) for row in _channel_rows(ch)),
    ("RCMAP_ROLL", int, 1, 1, NUM_CONFIGURED, "channel", "channel of the roll stick"),
    ("RCMAP_PITCH", int, 2, 1, NUM_CONFIGURED, "channel", "channel of the pitch stick"),
    ("RCMAP_THROTTLE", int, 3, 1, NUM_CONFIGURED, "channel", "channel of the throttle stick"),
    ("RCMAP_YAW", int, 4, 1, NUM_CONFIGURED, "channel", "channel of the yaw stick"),
    ("THR_DZ", int, 100, 0, 300, "PWM", "altitude-holding modes: throttle deadzone about mid"),
    ("MAN_SPD_XY", float, 10.0, 1.0, 30.0, "m/s", "LOITER / POSCTL speed at full stick"),
    (
        "RC_OVERRIDE_TIME",
        float,
        3.0,
        -1.0,
        120.0,
        "s",
        "ArduCopter: an override lapses this long after it was sent; 0 overrides off, -1 never",
    ),
    (
        "FS_THR_ENABLE",
        int,
        1,
        0,
        7,
        "enum",
        "ArduCopter radio failsafe: 0 off, 1 RTL, 2 RTL (AUTO goes on), 3 land, 4-6 RTL, 7 brake",
    ),
    ("FS_THR_VALUE", int, 975, 910, 1100, "PWM", "throttle below this is a radio failsafe"),
    ("SIM_RC_FAIL", int, 0, 0, 2, "enum", "transmitter: 0 on, 1 no pulses, 2 throttle at 950"),
    (
        "ARMING_RUDDER",
        int,
        2,
        0,
        2,
        "enum",
        "stick gesture: 0 off, 1 arm (throttle down, yaw right), 2 and disarm (yaw left)",
    ),
    ("COM_RC_LOSS_T", float, 0.5, 0.0, 35.0, "s", "PX4: manual control lost after this long"),
    ("NAV_RCL_ACT", int, 2, 0, 3, "enum", "PX4 manual-control loss: 0 none, 1 hold, 2 RTL, 3 land"),
)
