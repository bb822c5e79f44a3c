"""RC input and the stick mapping, pure: channels, overrides, lapse, sticks, failsafe actions."""

from __future__ import annotations

import math

import pytest
from pymavlink.dialects.v20 import ardupilotmega as mavlink2

from trisar_fleet.contract.personality import FlightMode
from trisar_fleet.mavlink import rc as rc_wire
from trisar_fleet.vehicle import manual
from trisar_fleet.vehicle.manual_flight import fs_thr_action
from trisar_fleet.vehicle.params import FailsafeAction, ParamTable
from trisar_fleet.vehicle.rc import (
    NUM_CHANNELS,
    RcInput,
    RcStyle,
    Sticks,
    TransmitterFault,
    manual_control_pwm,
    stick_from_pwm,
    sticks_from_channels,
    throttle_from_pwm,
)

U16 = 65535
OK = TransmitterFault.NONE


def _channels(
    rc: RcInput, now: float, timeout: float = 3.0, fault: TransmitterFault = OK
) -> list[int]:
    return rc.channels(now, timeout, fault, throttle_channel=3)


def test_the_transmitter_is_neutral_with_the_personalitys_throttle() -> None:
    assert _channels(RcInput(RcStyle.ARDUPILOT), 0.0)[:4] == [1500, 1500, 1000, 1500]
    assert _channels(RcInput(RcStyle.PX4), 0.0)[:4] == [1500, 1500, 1500, 1500]
    rc = RcInput()
    assert _channels(rc, 0.0, fault=TransmitterFault.NO_PULSES) == [0] * NUM_CHANNELS
    assert _channels(rc, 0.0, fault=TransmitterFault.THROTTLE_LOW)[2] == 950


def test_override_release_and_ignore_follow_the_spec() -> None:
    rc = RcInput()
    high = [0] * 10
    assert rc.override([1600, 1400, 1700, U16, 0, 0, 0, 0, 1234, *high], 0.0) == 4
    ch = _channels(rc, 1.0)
    assert ch[:4] == [1600, 1400, 1700, 1500] and ch[8] == 1234
    rc.override([0, U16, U16, U16, U16, U16, U16, U16, U16 - 1, *high], 1.0)  # release 1 and 9
    ch = _channels(rc, 1.5)
    assert ch[0] == 1500 and ch[1] == 1400 and ch[8] == 1500
    rc.override([U16] * 8 + [0] * 10, 1.5)  # ignore everything: nothing changes, no new input
    assert rc.last_input_s == 0.0  # the releases were no input either


def test_an_override_lapses_per_channel_after_its_timeout() -> None:
    rc = RcInput()
    rc.override([1600, 1600, 1600, 1600], 0.0)
    rc.override([U16, 1700], 2.0)
    assert _channels(rc, 0.5, timeout=0.0)[0] == 1500  # 0: overrides off (ArduPilot)
    assert _channels(rc, 3.5, timeout=-1.0)[0] == 1600  # -1: never lapses
    ch = _channels(rc, 3.5)
    assert ch[0] == 1500 and ch[1] == 1700  # channel 1 lapsed at 3 s, channel 2 lives on
    assert rc.active == 1 and _channels(rc, 3.5, timeout=-1.0)[0] == 1500  # gone once lapsed
    assert rc.input_lost(5.1, 3.0) and not rc.input_lost(4.9, 3.0)


def test_manual_control_maps_onto_the_rcmap_channels() -> None:
    rc = RcInput(RcStyle.PX4)
    channel_of = {"roll": 2, "pitch": 1, "throttle": 3, "yaw": 4}
    axes = {"pitch": 1000.0, "roll": -500.0, "throttle": 500.0, "yaw": 32767.0}
    assert rc.manual_control(axes, channel_of, 0.0) == 3  # yaw INT16_MAX: not given
    assert _channels(rc, 0.1, timeout=0.5)[:4] == [1000, 1250, 1500, 1500]
    assert manual_control_pwm("throttle", -50.0) == 1000
    assert manual_control_pwm("roll", math.nan) is None
    assert not rc.input_lost(0.5, 0.5) and rc.input_lost(0.51, 0.5)


@pytest.mark.parametrize(
    ("pwm", "stick"),
    [(1500, 0.0), (1519, 0.0), (1481, 0.0), (2000, 1.0), (1000, -1.0), (1750, 0.5), (2100, 1.0)],
)
def test_a_stick_has_its_deadzone_about_the_trim(pwm: int, stick: float) -> None:
    assert stick_from_pwm(pwm, 1000, 2000, 1500, 20) == pytest.approx(
        stick if stick in (0.0, 1.0, -1.0) else (pwm - 1520) / 480
    )


def test_the_throttle_has_its_deadzone_at_the_bottom() -> None:
    assert throttle_from_pwm(1000, 1000, 2000, 30) == 0.0
    assert throttle_from_pwm(1030, 1000, 2000, 30) == 0.0
    assert throttle_from_pwm(1515, 1000, 2000, 30) == pytest.approx(0.5)
    assert throttle_from_pwm(2000, 1000, 2000, 30) == 1.0


def test_sticks_follow_rcmap_and_the_channel_parameters() -> None:
    params = ParamTable()
    ch = [1500] * NUM_CHANNELS
    ch[0], ch[1], ch[2], ch[3] = 2000, 1000, 2000, 1500
    assert sticks_from_channels(ch, params.values) == Sticks(1.0, -1.0, 0.0, 1.0)
    params.set("RCMAP_ROLL", 2)
    params.set("RCMAP_PITCH", 1)
    params.set("RC4_TRIM", 1400)
    s = sticks_from_channels(ch, params.values)
    assert s is not None and (s.roll, s.pitch) == (-1.0, 1.0) and s.yaw > 0.1
    ch[2] = 0
    assert sticks_from_channels(ch, params.values) is None  # the throttle has no value


def test_thrust_is_hover_at_mid_stick() -> None:
    assert manual.thrust_fraction(0.0, 0.54) == 0.0
    assert manual.thrust_fraction(0.5, 0.54) == pytest.approx(0.54)
    assert manual.thrust_fraction(1.0, 0.54) == pytest.approx(1.0)
    assert manual.thrust_fraction(0.75, 0.54) == pytest.approx(0.77)


def test_climb_rate_has_a_deadzone_about_mid() -> None:
    up, dn = 5.0, 3.0
    assert manual.climb_rate(0.5, 100, up, dn) == 0.0
    assert manual.climb_rate(0.59, 100, up, dn) == 0.0
    assert manual.climb_rate(1.0, 100, up, dn) == pytest.approx(up)
    assert manual.climb_rate(0.0, 100, up, dn) == pytest.approx(-dn)
    assert manual.climb_rate(0.8, 100, up, dn) == pytest.approx(up * 0.2 / 0.4)


def test_lean_angles_are_limited_on_a_circle() -> None:
    limit = math.radians(35)
    roll, pitch = manual.lean_angles(Sticks(1.0, 1.0, 0.0, 0.5), limit)
    assert math.hypot(roll, pitch) == pytest.approx(limit) and roll == pytest.approx(pitch)
    assert manual.lean_angles(Sticks(0.5, 0.0, 0.0, 0.5), limit) == (pytest.approx(limit / 2), 0.0)


def test_stick_velocity_is_in_the_headings_frame() -> None:
    forward = Sticks(0.0, -1.0, 0.0, 0.5)  # pitch pushed
    right = Sticks(1.0, 0.0, 0.0, 0.5)
    assert manual.body_velocity_enu(forward, 0.0, 10.0) == pytest.approx((0.0, 10.0))  # north
    assert manual.body_velocity_enu(right, 0.0, 10.0) == pytest.approx((10.0, 0.0))  # east
    assert manual.body_velocity_enu(forward, math.pi / 2, 10.0) == pytest.approx((10.0, 0.0))
    assert manual.body_velocity_enu(right, math.pi / 2, 10.0) == pytest.approx((0.0, -10.0))


def test_yaw_and_angle_boost() -> None:
    assert manual.yaw_rate(Sticks(0.0, 0.0, -0.5, 0.5), 2.0) == -1.0
    tilt = math.radians(30)
    assert manual.tilted_thrust_n(10.0, tilt, 0.0, 100.0) == pytest.approx(10.0 / math.cos(tilt))
    assert manual.tilted_thrust_n(10.0, 0.0, 0.0, 8.0) == 8.0


@pytest.mark.parametrize(
    ("value", "mode", "action"),
    [
        (0, FlightMode.POSCTL, FailsafeAction.NONE),
        (1, FlightMode.AUTO, FailsafeAction.RTL),
        (2, FlightMode.AUTO, FailsafeAction.NONE),
        (2, FlightMode.POSCTL, FailsafeAction.RTL),
        (3, FlightMode.MANUAL, FailsafeAction.LAND),
        (5, FlightMode.MANUAL, FailsafeAction.LAND),
        (7, FlightMode.MANUAL, FailsafeAction.HOLD),
    ],
)
def test_fs_thr_enable_numbers_are_arducopters(
    value: int, mode: FlightMode, action: FailsafeAction
) -> None:
    assert fs_thr_action(value, mode) is action


def test_rc_channels_on_the_wire() -> None:
    live = rc_wire.RcSnapshot(tuple([1500, 1500, 1000, 1500] + [1500] * 14), (1000, 1100))
    msg = mavlink2.MAVLink_rc_channels_message(*rc_wire.rc_channels(1234, live))
    assert (msg.chancount, msg.chan3_raw, msg.chan16_raw, msg.chan17_raw, msg.rssi) == (
        16,
        1000,
        1500,
        U16,
        254,
    )
    dead = mavlink2.MAVLink_rc_channels_message(*rc_wire.rc_channels(0, rc_wire.NO_RC))
    assert (dead.chancount, dead.chan1_raw, dead.rssi) == (0, U16, 255)
    servo = mavlink2.MAVLink_servo_output_raw_message(*rc_wire.servo_output_raw(5, live))
    assert (servo.servo1_raw, servo.servo2_raw, servo.servo3_raw) == (1000, 1100, 0)
