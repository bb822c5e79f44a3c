"""Zenoh key expressions of a fleet; `<fleet>` namespaces everything so fleets never cross.

Layout::

    trisar/<fleet>/vehicle/<id>/state   VehicleTelemetry, published by vehicle <id> (its sysid)
    trisar/<fleet>/vehicle/<id>/alive   liveliness token held while the drone process lives
    trisar/<fleet>/vehicle/<id>/stats   LinkStats: the drone's MAVLink link counters, ~1 Hz wall
    trisar/<fleet>/sim/clock            ClockTick, published by the ground station in lockstep
    trisar/<fleet>/sim/reset            SimReset: put vehicles back at an episode's start
    trisar/<fleet>/sim/wind             SimWind: the steady wind every vehicle flies in
"""

from __future__ import annotations

import re

from trisar_fleet.contract.errors import ContractError

_FLEET_NAME = re.compile(r"^[A-Za-z0-9][A-Za-z0-9_-]{0,63}$")
ROOT = "trisar"


def check_fleet_name(fleet: str) -> str:
    """Return the fleet name if it is a safe single key chunk, else raise ContractError."""
    if not _FLEET_NAME.match(fleet):
        raise ContractError(
            f"fleet name {fleet!r} must be 1-64 letters, digits, '_' or '-', starting alphanumeric"
        )
    return fleet


def vehicle_state(fleet: str, vehicle_id: int) -> str:
    """Key one vehicle publishes its state on."""
    return f"{ROOT}/{check_fleet_name(fleet)}/vehicle/{vehicle_id}/state"


def vehicle_states(fleet: str) -> str:
    """Key expression matching every vehicle's state in a fleet."""
    return f"{ROOT}/{check_fleet_name(fleet)}/vehicle/*/state"


def vehicle_alive(fleet: str, vehicle_id: int) -> str:
    """Liveliness token of one drone process."""
    return f"{ROOT}/{check_fleet_name(fleet)}/vehicle/{vehicle_id}/alive"


def vehicles_alive(fleet: str) -> str:
    """Key expression matching every drone's liveliness token."""
    return f"{ROOT}/{check_fleet_name(fleet)}/vehicle/*/alive"


def vehicle_stats(fleet: str, vehicle_id: int) -> str:
    """Key one drone publishes its MAVLink link counters on (contract/linkstats.py)."""
    return f"{ROOT}/{check_fleet_name(fleet)}/vehicle/{vehicle_id}/stats"


def sim_clock(fleet: str) -> str:
    """Key of the lockstep clock."""
    return f"{ROOT}/{check_fleet_name(fleet)}/sim/clock"


def sim_reset(fleet: str) -> str:
    """Key of episode resets."""
    return f"{ROOT}/{check_fleet_name(fleet)}/sim/reset"


def sim_wind(fleet: str) -> str:
    """Key of the wind setting."""
    return f"{ROOT}/{check_fleet_name(fleet)}/sim/wind"


def vehicle_id_of(key: str) -> int:
    """Return the vehicle id in a `.../vehicle/<id>/...` key; raise ContractError otherwise."""
    parts = key.split("/")
    try:
        return int(parts[parts.index("vehicle") + 1])
    except (ValueError, IndexError) as exc:
        raise ContractError(f"key {key!r} names no vehicle id") from exc
