"""Mode tables agree with pymavlink's own tables, the authority on names and numbers."""

from __future__ import annotations

import pytest
from pymavlink import mavutil

from trisar_fleet.contract.errors import ContractError
from trisar_fleet.contract.personality import (
    ARDUCOPTER_MODES,
    PX4_MODES,
    FlightMode,
    Personality,
    mode_table,
)


def test_arducopter_numbers_match_pymavlink() -> None:
    for number, name in ARDUCOPTER_MODES.names.items():
        assert mavutil.mode_mapping_acm[number] == name


def test_px4_names_match_pymavlink() -> None:
    for number, name in PX4_MODES.names.items():
        main, sub = (number >> 16) & 0xFF, (number >> 24) & 0xFF
        _base_mode, px4_main, px4_sub = mavutil.px4_map[name]
        assert (main, sub) == (px4_main, px4_sub)


def test_px4_offboard_number() -> None:
    assert PX4_MODES.custom_mode(FlightMode.GUIDED) == 393216
    assert PX4_MODES.custom_mode(FlightMode.LAND) == 100925440


# Modes that share a number with another: ArduCopter takes off in GUIDED; PX4 has no POSHOLD.
SHARED_NUMBERS = {
    Personality.ARDUCOPTER: {FlightMode.TAKEOFF: FlightMode.GUIDED},
    Personality.PX4: {FlightMode.POSHOLD: FlightMode.POSCTL},
}


@pytest.mark.parametrize("personality", list(Personality))
def test_every_mode_round_trips(personality: Personality) -> None:
    table = mode_table(personality)
    for mode in FlightMode:
        decoded = table.decode(table.custom_mode(mode))
        assert decoded is SHARED_NUMBERS[personality].get(mode, mode)


def test_stick_mode_numbers() -> None:
    assert [ARDUCOPTER_MODES.decode(n) for n in (0, 2, 5, 16)] == [
        FlightMode.MANUAL,
        FlightMode.ALT_HOLD,
        FlightMode.POSCTL,
        FlightMode.POSHOLD,
    ]
    assert [PX4_MODES.decode(m << 16) for m in (1, 2, 3, 7)] == [
        FlightMode.MANUAL,
        FlightMode.ALT_HOLD,
        FlightMode.POSCTL,
        FlightMode.MANUAL,  # STABILIZED flies as MANUAL on a multicopter
    ]


def test_brake_decodes_as_hold() -> None:
    assert ARDUCOPTER_MODES.decode(17) is FlightMode.HOLD


def test_unknown_mode_is_an_error() -> None:
    with pytest.raises(ContractError, match="custom_mode 1234"):
        ARDUCOPTER_MODES.decode(1234)


def test_personality_from_heartbeat() -> None:
    assert Personality.from_mav_autopilot(3) is Personality.ARDUCOPTER
    assert Personality.from_mav_autopilot(12) is Personality.PX4
    assert Personality.from_mav_autopilot(0) is Personality.PX4  # as MAVSDK treats generic
    assert Personality.ARDUCOPTER.mav_autopilot == 3
