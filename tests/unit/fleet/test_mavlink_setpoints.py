"""SET_POSITION_TARGET_* decoding: type_mask honoured, LOCAL_NED and BODY_NED, bad values out."""

from __future__ import annotations

import math

import pytest

from trisar_fleet.mavlink.setpoints import DecodedSetpoint, NotFlown, decode_velocity

VEL_ONLY = 3527
NAN = float("nan")


def test_local_ned_velocity_to_enu() -> None:
    d = decode_velocity(1, VEL_ONLY, (5.0, 1.0, -2.0), NAN, NAN, 0.3)
    assert isinstance(d, DecodedSetpoint)
    assert d.setpoint.vel_enu_m_s == (1.0, 5.0, 2.0)
    assert d.setpoint.yaw_enu_rad is None and d.setpoint.yaw_rate_rad_s is None


def test_body_ned_rotates_by_heading() -> None:
    d = decode_velocity(8, VEL_ONLY, (2.0, 0.0, 0.0), NAN, NAN, math.pi / 2)  # facing east
    assert isinstance(d, DecodedSetpoint)
    assert d.vel_ned_m_s == pytest.approx((0.0, 2.0, 0.0), abs=1e-12)
    assert d.setpoint.vel_enu_m_s == pytest.approx((2.0, 0.0, 0.0), abs=1e-12)


def test_yaw_and_yaw_rate_when_not_masked() -> None:
    d = decode_velocity(1, VEL_ONLY & ~1024, (0.0, 0.0, 0.0), 0.0, NAN, 0.0)  # yaw north
    assert isinstance(d, DecodedSetpoint)
    assert d.setpoint.yaw_enu_rad == pytest.approx(math.pi / 2)
    d = decode_velocity(1, VEL_ONLY & ~2048, (0.0, 0.0, 0.0), NAN, 0.5, 0.0)
    assert isinstance(d, DecodedSetpoint) and d.setpoint.yaw_rate_rad_s == -0.5


def test_global_int_frames_carry_ned_velocity() -> None:
    for frame in (5, 6, 11):
        d = decode_velocity(frame, VEL_ONLY, (1.0, 0.0, 0.0), NAN, NAN, 1.0)
        assert isinstance(d, DecodedSetpoint) and d.vel_ned_m_s == (1.0, 0.0, 0.0)


@pytest.mark.parametrize(
    ("vel", "yaw", "mask"),
    [
        ((NAN, 0.0, 0.0), NAN, VEL_ONLY),
        ((0.0, math.inf, 0.0), NAN, VEL_ONLY),
        ((1e6, 0.0, 0.0), NAN, VEL_ONLY),
        ((0.0, 0.0, 0.0), NAN, VEL_ONLY & ~1024),
    ],
)
def test_bad_values_are_invalid(vel: tuple[float, float, float], yaw: float, mask: int) -> None:
    d = decode_velocity(1, mask, vel, yaw, NAN, 0.0)
    assert isinstance(d, NotFlown) and d.invalid


def test_position_only_and_unknown_frames_are_unsupported() -> None:
    d = decode_velocity(1, 0b110111111000, (0.0, 0.0, 0.0), NAN, NAN, 0.0)
    assert isinstance(d, NotFlown) and not d.invalid
    d = decode_velocity(2, VEL_ONLY, (0.0, 0.0, 0.0), NAN, NAN, 0.0)
    assert isinstance(d, NotFlown) and not d.invalid
