"""Contract payloads: telemetry and sim-control encode/decode both ways, and refuse bad bytes."""

from __future__ import annotations

import json
from dataclasses import replace

import numpy as np
import pytest

from trisar_fleet.contract import keys
from trisar_fleet.contract.errors import ContractError, SchemaVersionError
from trisar_fleet.contract.personality import Personality
from trisar_fleet.contract.ports import gcs_port, system_id
from trisar_fleet.contract.simcontrol import ClockTick, SimReset, SimWind, VehicleStart
from trisar_fleet.contract.telemetry import VehicleTelemetry
from trisar_fleet.contract.zenoh_config import ZenohMode, ZenohSettings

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


@pytest.mark.parametrize(
    "payload",
    [b"", b"\xff\xfe", b"[]", b'{"kind":"vehicle_state","v":1}', b"not json at all"],
)
def test_telemetry_refuses_garbage(payload: bytes) -> None:
    with pytest.raises(ContractError):
        VehicleTelemetry.decode(payload)


def test_telemetry_refuses_other_version() -> None:
    obj = json.loads(SAMPLE.encode())
    obj["v"] = 99
    with pytest.raises(SchemaVersionError, match="99"):
        VehicleTelemetry.decode(json.dumps(obj).encode())


def test_telemetry_refuses_nan_position() -> None:
    obj = json.loads(SAMPLE.encode())
    obj["pos"] = [float("nan"), 0.0, 0.0]
    with pytest.raises(ContractError, match="not finite"):
        VehicleTelemetry.decode(json.dumps(obj).encode())


def _with(**fields: object) -> bytes:
    return json.dumps({**json.loads(SAMPLE.encode()), **fields}).encode()


@pytest.mark.parametrize(
    ("fields", "bad"),
    [
        ({"id": True}, "id"),
        ({"tick": 1.0}, "tick"),
        ({"armed": 1}, "armed"),
        ({"mode": 4}, "mode"),
        ({"rpy": [0.0, float("inf"), 0.0]}, "rpy"),
        ({"vel": [0.0, 0.0]}, "vel"),
        ({"acc": None}, "acc"),
    ],
)
def test_telemetry_refuses_each_mistyped_field_by_name(fields: dict, bad: str) -> None:
    with pytest.raises(ContractError, match=rf"vehicle_state\.{bad}"):
        VehicleTelemetry.decode(_with(**fields))


def test_telemetry_takes_integers_where_floats_are_written() -> None:
    decoded = VehicleTelemetry.decode(_with(t=12, bat=97, pos=[1, -2, 10.5]))
    assert decoded == replace(SAMPLE, sim_time_s=12.0, battery_pct=97.0)
    assert all(type(v) is float for v in (*decoded.pos_enu_m, decoded.sim_time_s))


def _dumped(t: VehicleTelemetry) -> bytes:
    """The general JSON path's bytes, which the encoder's direct formatting must equal."""
    body = {"id": t.vehicle_id, "t": t.sim_time_s, "pos": list(t.pos_enu_m)}
    body |= {"vel": list(t.vel_enu_m_s), "acc": list(t.accel_enu_m_s2)}
    body |= {"rpy": list(t.attitude_rpy_rad), "bat": t.battery_pct, "mode": t.mode}
    body |= {"armed": t.armed, "landed": t.landed, "tick": t.tick}
    return json.dumps({"kind": "vehicle_state", "v": 1, **body}, separators=(",", ":")).encode()


@pytest.mark.parametrize(
    "change",
    [
        {},
        {"pos_enu_m": (-0.0, 1e-5, 1.2345678901234567e16), "tick": -1},
        {"vel_enu_m_s": (5e-324, -1.7976931348623157e308, 0.1 + 0.2), "vehicle_id": 255},
        {"armed": False, "landed": True, "mode": 'odd "mode"\\\n'},
        {"battery_pct": float("nan")},
        {"attitude_rpy_rad": (0.0, float("-inf"), 0.0)},
        {"pos_enu_m": (1, 2, 3), "battery_pct": 97},
        {"sim_time_s": np.float64(1.25), "vel_enu_m_s": tuple(np.array([0.5, 1.0, 2.0]))},
        {"vehicle_id": True, "armed": 1},
    ],
)
def test_telemetry_encodes_the_general_json_bytes(change: dict) -> None:
    sample = replace(SAMPLE, **change)
    assert sample.encode() == _dumped(sample)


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
