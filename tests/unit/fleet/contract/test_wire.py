"""Contract payloads: telemetry and sim-control encode/decode both ways, and refuse bad bytes."""

from __future__ import annotations

import json
import re
import struct
from dataclasses import replace

import numpy as np
import pytest

from trisar_fleet.contract import keys
from trisar_fleet.contract.errors import ContractError, SchemaVersionError
from trisar_fleet.contract.personality import FlightMode, Personality
from trisar_fleet.contract.ports import gcs_port, system_id
from trisar_fleet.contract.simcontrol import ClockTick, SimReset, SimWind, VehicleStart
from trisar_fleet.contract.telemetry import TELEMETRY_RECORD_BYTES, VehicleTelemetry
from trisar_fleet.contract.zenoh_config import ZenohMode, ZenohSettings
from trisar_fleet.drone import state_record
from trisar_fleet.vehicle.types import VehicleState

SAMPLE = VehicleTelemetry(
    vehicle_id=3,
    sim_time_s=12.3,
    pos_enu_m=(1.0, -2.0, 10.5),
    vel_enu_m_s=(0.1, 0.2, -0.3),
    accel_enu_m_s2=(0.0, 0.0, 0.01),
    attitude_rpy_rad=(0.01, -0.02, 1.5),
    battery_pct=97.5,
    mode="guided",
    armed=True,
    landed=False,
    tick=123,
)


def test_telemetry_round_trip() -> None:
    assert VehicleTelemetry.decode(SAMPLE.encode()) == SAMPLE


def test_telemetry_record_layout_is_the_documented_one() -> None:
    """docs/architecture.md#the-state-record: 144 bytes, little-endian, at these offsets."""
    payload = SAMPLE.encode()
    assert len(payload) == TELEMETRY_RECORD_BYTES == 144
    assert payload[:4] == b"TV\x02\x01"  # magic, version 2, flags: armed
    assert struct.unpack_from("<Iq", payload, 4) == (3, 123)
    floats = struct.unpack_from("<14d", payload, 16)
    assert floats == (12.3, 1.0, -2.0, 10.5, 0.1, 0.2, -0.3, 0.0, 0.0, 0.01, 0.01, -0.02, 1.5, 97.5)
    assert payload[128:] == b"guided".ljust(16, b"\0")
    landed = replace(SAMPLE, armed=False, landed=True).encode()
    assert landed[3] == 0x02


@pytest.mark.parametrize(
    "payload",
    [
        b"",
        b"\xff\xfe",
        b"[]",
        b'{"kind":"vehicle_state","v":1}',
        b"not json at all",
        SAMPLE.encode()[:-1],
        SAMPLE.encode() + b"\0",
    ],
)
def test_telemetry_refuses_garbage(payload: bytes) -> None:
    with pytest.raises(ContractError):
        VehicleTelemetry.decode(payload)


@pytest.mark.parametrize("version", [1, 3, 99])
def test_telemetry_refuses_other_version(version: int) -> None:
    payload = bytearray(SAMPLE.encode())
    payload[2] = version
    with pytest.raises(SchemaVersionError, match=f"version {version} is not 2"):
        VehicleTelemetry.decode(bytes(payload) + b"longer in another version")


def _patched(offset: int, fmt: str, *values: object) -> bytes:
    payload = bytearray(SAMPLE.encode())
    struct.pack_into(fmt, payload, offset, *values)
    return bytes(payload)


@pytest.mark.parametrize(
    ("offset", "value", "bad"),
    [
        (24, float("nan"), "pos"),
        (56, float("inf"), "vel"),
        (88, float("-inf"), "acc"),
        (104, float("nan"), "rpy"),
    ],
)
def test_telemetry_refuses_each_non_finite_vector_by_name(
    offset: int, value: float, bad: str
) -> None:
    with pytest.raises(ContractError, match=rf"vehicle_state\.{bad} = .* is not finite"):
        VehicleTelemetry.decode(_patched(offset, "<d", value))


@pytest.mark.parametrize(
    ("offset", "fmt", "value", "bad"),
    [
        (3, "<B", 0x04, "flags"),
        (128, "<16s", b"", "mode"),
        (128, "<16s", b"gu\0ded", "mode"),
        (128, "<16s", "gü".encode(), "mode"),
    ],
)
def test_telemetry_refuses_bad_flags_and_modes_by_name(
    offset: int, fmt: str, value: object, bad: str
) -> None:
    with pytest.raises(ContractError, match=rf"vehicle_state\.{bad}"):
        VehicleTelemetry.decode(_patched(offset, fmt, value))


@pytest.mark.parametrize(
    "change",
    [
        {"mode": ""},
        {"mode": "x" * 17},
        {"mode": "gü"},
        {"mode": "a\0b"},
        {"mode": 4},
        {"vehicle_id": -1},
        {"vehicle_id": 2**32},
        {"tick": 2**63},
        {"pos_enu_m": (0.0, 0.0)},
        {"battery_pct": "full"},
    ],
)
def test_telemetry_encode_refuses_what_the_record_cannot_hold(change: dict) -> None:
    with pytest.raises(ContractError):
        replace(SAMPLE, **change).encode()


@pytest.mark.parametrize(
    "change",
    [
        {"pos_enu_m": (-0.0, 1e-5, 1.2345678901234567e16), "tick": -1},
        {"vel_enu_m_s": (5e-324, -1.7976931348623157e308, 0.1 + 0.2), "vehicle_id": 255},
        {"pos_enu_m": (1e308, 1e308, 1e308)},  # finite, though their sum is not
        {"armed": False, "landed": True, "mode": "x" * 16},
        {"battery_pct": float("nan"), "sim_time_s": 0.0},
    ],
)
def test_telemetry_round_trips_edge_values_exactly(change: dict) -> None:
    sample = replace(SAMPLE, **change)
    decoded = VehicleTelemetry.decode(sample.encode())
    assert repr(decoded) == repr(sample)  # repr: -0.0 and NaN compare as written


def test_telemetry_takes_integers_and_numpy_where_floats_are_written() -> None:
    sample = replace(
        SAMPLE, sim_time_s=np.float64(12.0), battery_pct=97, pos_enu_m=(1, -2, 10.5), armed=1
    )
    decoded = VehicleTelemetry.decode(sample.encode())
    assert decoded == replace(SAMPLE, sim_time_s=12.0, battery_pct=97.0)
    assert all(type(v) is float for v in (*decoded.pos_enu_m, decoded.sim_time_s))
    assert decoded.armed is True


STATE = VehicleState(
    sim_time_s=12.3,
    pos_enu_m=(1.0, -2.0, 10.5),
    vel_enu_m_s=(0.1, 0.2, -0.3),
    accel_enu_m_s2=(0.0, 0.0, 0.01),
    attitude_rpy_rad=(0.01, -0.02, 1.5),
    body_rates_rad_s=(0.3, 0.2, 0.1),
    battery_pct=97.5,
    mode=FlightMode.GUIDED,
    armed=True,
    landed=False,
    ready_to_arm=False,
    home_enu_m=(0.0, 0.0, 0.0),
)


def _telemetry_of(vehicle_id: int, state: VehicleState, tick: int) -> VehicleTelemetry:
    return VehicleTelemetry(
        vehicle_id=vehicle_id,
        sim_time_s=state.sim_time_s,
        pos_enu_m=state.pos_enu_m,
        vel_enu_m_s=state.vel_enu_m_s,
        accel_enu_m_s2=state.accel_enu_m_s2,
        attitude_rpy_rad=state.attitude_rpy_rad,
        battery_pct=state.battery_pct,
        mode=state.mode.value,
        armed=state.armed,
        landed=state.landed,
        tick=tick,
    )


@pytest.mark.parametrize(
    ("change", "vehicle_id", "tick"),
    [
        ({}, 3, 123),
        ({"pos_enu_m": (float("nan"), float("inf"), -0.0)}, 1, -1),  # encoded, refused by decode
        ({"vel_enu_m_s": (5e-324, -1.7976931348623157e308, 0.1 + 0.2)}, 2**32 - 1, 2**63 - 1),
        ({"battery_pct": float("nan"), "sim_time_s": -0.0}, 200, 0),
        ({"mode": FlightMode.POSHOLD, "armed": False, "landed": True}, 7, -(2**63)),
        ({"accel_enu_m_s2": (1e308, 1e308, 1e308), "attitude_rpy_rad": (-3.2, 0.0, 7.0)}, 5, 9),
    ],
)
def test_a_drone_packs_its_state_as_the_telemetry_dataclass_encodes_it(
    change: dict, vehicle_id: int, tick: int
) -> None:
    state = STATE._replace(**change)
    record = state_record(vehicle_id, state, tick)
    assert record == _telemetry_of(vehicle_id, state, tick).encode()
    if "pos_enu_m" not in change:  # repr: -0.0 and NaN compare as written
        assert repr(VehicleTelemetry.decode(record)) == repr(_telemetry_of(vehicle_id, state, tick))


@pytest.mark.parametrize(
    ("change", "vehicle_id", "tick"),
    [({"pos_enu_m": (0.0, 0.0)}, 3, 1), ({}, -1, 1), ({}, 3, 2**63)],
)
def test_a_drone_state_the_record_cannot_hold_is_refused_as_the_dataclass_refuses_it(
    change: dict, vehicle_id: int, tick: int
) -> None:
    state = STATE._replace(**change)
    with pytest.raises(ContractError) as expected:
        _telemetry_of(vehicle_id, state, tick).encode()
    with pytest.raises(ContractError, match=re.escape(str(expected.value))):
        state_record(vehicle_id, state, tick)


def test_clock_tick_round_trip() -> None:
    tick = ClockTick(tick=7, t_next_s=0.8, setpoint_seqs={1: 250, 2: 3})
    assert ClockTick.decode(tick.encode()) == tick


def test_reset_and_wind_round_trip() -> None:
    reset = SimReset("ep-1", (VehicleStart(1, (4.0, 0.0, 0.0), 0.5, 90.0),))
    assert SimReset.decode(reset.encode()) == reset
    wind = SimWind((5.0, 0.0, 0.0))
    assert SimWind.decode(wind.encode()) == wind


def test_keys() -> None:
    assert keys.vehicle_state("alpha", 2) == "trisar/alpha/vehicle/2/state"
    assert keys.vehicle_id_of("trisar/alpha/vehicle/17/state") == 17
    with pytest.raises(ContractError):
        keys.vehicle_states("bad/name")
    with pytest.raises(ContractError):
        keys.vehicle_id_of("trisar/alpha/sim/clock")


def test_ports_follow_the_sitl_conventions() -> None:
    assert [gcs_port(Personality.ARDUCOPTER, i) for i in range(3)] == [14550, 14560, 14570]
    assert [gcs_port(Personality.PX4, i) for i in range(3)] == [14540, 14541, 14542]
    assert gcs_port(Personality.ARDUCOPTER, 2, base=20000) == 20020
    assert system_id(0) == 1
    with pytest.raises(ValueError):
        gcs_port(Personality.ARDUCOPTER, 7000)


def test_zenoh_settings() -> None:
    settings = ZenohSettings(ZenohMode.CLIENT, connect=("tcp/127.0.0.1:7447",))
    items = dict(settings.json5_items())
    assert items["scouting/multicast/enabled"] == "false"
    assert json.loads(items["connect/endpoints"]) == ["tcp/127.0.0.1:7447"]
    with pytest.raises(ContractError):
        ZenohSettings(ZenohMode.CLIENT)
    with pytest.raises(ContractError):
        ZenohSettings(ZenohMode.ROUTER, listen=("udp/1.2.3.4",))
