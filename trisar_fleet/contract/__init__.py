"""The fleet's public contract: the only part of trisar_fleet that trisar_gcs imports.

Frames, the telemetry and sim-control schemas, Zenoh key names and session settings, the MAVLink
port convention, personalities and their mode tables, the energy model, and the error root.
"""

from trisar_fleet.contract.energy import EnergyModel
from trisar_fleet.contract.errors import ContractError, SchemaVersionError, TrisarError
from trisar_fleet.contract.frames import (
    GeodeticOrigin,
    enu_to_geodetic,
    enu_to_ned,
    geodetic_to_enu,
    ned_to_enu,
    wrap_pi,
    yaw_enu_to_ned,
    yaw_ned_to_enu,
)
from trisar_fleet.contract.personality import FlightMode, ModeTable, Personality, mode_table
from trisar_fleet.contract.simcontrol import ClockTick, SimReset, SimWind, VehicleStart
from trisar_fleet.contract.telemetry import TELEMETRY_SCHEMA_VERSION, VehicleTelemetry
from trisar_fleet.contract.zenoh_config import ZenohMode, ZenohSettings

__all__ = [
    "TELEMETRY_SCHEMA_VERSION",
    "ClockTick",
    "ContractError",
    "EnergyModel",
    "FlightMode",
    "GeodeticOrigin",
    "ModeTable",
    "Personality",
    "SchemaVersionError",
    "SimReset",
    "SimWind",
    "TrisarError",
    "VehicleStart",
    "VehicleTelemetry",
    "ZenohMode",
    "ZenohSettings",
    "enu_to_geodetic",
    "enu_to_ned",
    "geodetic_to_enu",
    "mode_table",
    "ned_to_enu",
    "wrap_pi",
    "yaw_enu_to_ned",
    "yaw_ned_to_enu",
]
