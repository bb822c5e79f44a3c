"""Parameter bridge: each personality's integer encoding, aliases, refusals that change nothing."""

from __future__ import annotations

import math
import struct

import pytest
from hypothesis import given
from hypothesis import strategies as st

from trisar_fleet.contract.personality import Personality
from trisar_fleet.mavlink.params import (
    MAV_PARAM_TYPE_INT32,
    MAV_PARAM_TYPE_REAL32,
    LocalParams,
    ParamBridge,
    ParamRefused,
    ParamTableSource,
    ScaledAlias,
    decode_value,
    encode_value,
)
from trisar_fleet.vehicle.params import ParamTable


@given(st.integers(-(2**22), 2**23 - 1))
def test_px4_bytewise_round_trip(value: int) -> None:
    """Every int whose bytes are a denormal or a quiet NaN survives a Python float.

    (Bit patterns of signalling NaNs are quieted by float conversion; no PX4 parameter uses them.)
    """
    wire = encode_value(value, True, Personality.PX4)
    assert math.isnan(wire) or wire == struct.unpack("<f", struct.pack("<i", value))[0]
    assert decode_value(wire, MAV_PARAM_TYPE_INT32, Personality.PX4) == value


@given(st.integers(-(2**24), 2**24))
def test_ardupilot_c_cast_round_trip(value: int) -> None:
    wire = encode_value(value, True, Personality.ARDUCOPTER)
    assert wire == float(value)
    assert decode_value(wire, MAV_PARAM_TYPE_INT32, Personality.ARDUCOPTER) == value


def _bridge(personality: Personality) -> tuple[ParamBridge, ParamTable]:
    table = ParamTable()
    local = LocalParams({"COM_OF_LOSS_T": (1.0, 0.1, 60.0, False)})
    return ParamBridge(
        [ParamTableSource(table), local], personality, {"MIS_TAKEOFF_ALT": "TKOFF_ALT"}
    ), table


def test_bridge_lists_every_source_and_alias_in_one_index_space() -> None:
    bridge, table = _bridge(Personality.PX4)
    names = bridge.names()
    assert names[: len(table)] == [s.name for s in table.list()]
    assert "COM_OF_LOSS_T" in names and "MIS_TAKEOFF_ALT" in names
    assert bridge.count == len(table) + 2
    for i in range(bridge.count):
        e = bridge.entry_at(i)
        assert e.index == i and e.count == bridge.count
    with pytest.raises(KeyError):
        bridge.entry_at(bridge.count)


def test_alias_writes_through_to_the_vehicle_table() -> None:
    bridge, table = _bridge(Personality.PX4)
    bridge.set("MIS_TAKEOFF_ALT", 12.5, MAV_PARAM_TYPE_REAL32)
    assert table.get("TKOFF_ALT") == 12.5


def test_scaled_alias_shows_and_takes_its_own_units() -> None:
    table = ParamTable()
    bridge = ParamBridge(
        [ParamTableSource(table)],
        Personality.ARDUCOPTER,
        {"WPNAV_SPEED": ScaledAlias("WP_SPEED", 100.0)},
    )
    assert bridge.entry("WPNAV_SPEED").wire_value == 100.0 * table.get("WP_SPEED")
    assert bridge.set("WPNAV_SPEED", 500.0, MAV_PARAM_TYPE_REAL32).wire_value == 500.0
    assert table.get("WP_SPEED") == 5.0
    with pytest.raises(ParamRefused):
        bridge.set("WPNAV_SPEED", 10.0, MAV_PARAM_TYPE_REAL32)  # 0.1 m/s < WP_SPEED's 0.5
    assert table.get("WP_SPEED") == 5.0


@pytest.mark.parametrize("personality", list(Personality))
def test_integer_param_types_and_set(personality: Personality) -> None:
    bridge, table = _bridge(personality)
    e = bridge.entry("FS_GCS_ENABLE")
    assert e.param_type == MAV_PARAM_TYPE_INT32
    wire = encode_value(2, True, personality)
    assert bridge.set("FS_GCS_ENABLE", wire, MAV_PARAM_TYPE_INT32).wire_value == wire
    assert table.get("FS_GCS_ENABLE") == 2


@pytest.mark.parametrize("value", [1e6, -1.0, float("nan"), float("inf")])
def test_out_of_range_and_non_finite_are_refused_unchanged(value: float) -> None:
    bridge, table = _bridge(Personality.ARDUCOPTER)
    before = table.get("TKOFF_ALT")
    with pytest.raises(ParamRefused):
        bridge.set("TKOFF_ALT", value, MAV_PARAM_TYPE_REAL32)
    assert table.get("TKOFF_ALT") == before


def test_non_integral_int_and_unknown_name() -> None:
    bridge, table = _bridge(Personality.ARDUCOPTER)
    with pytest.raises(ParamRefused):
        bridge.set("FS_GCS_ENABLE", 1.5, MAV_PARAM_TYPE_REAL32)
    assert table.get("FS_GCS_ENABLE") == 1
    with pytest.raises(KeyError):
        bridge.set("NO_SUCH_PARAM", 1.0, MAV_PARAM_TYPE_REAL32)
