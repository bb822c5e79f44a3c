"""Who the vehicle says it is: AUTOPILOT_VERSION's capability bits, version, uid, and the banner.

Each capability bit names something the endpoint really handles
(docs/vehicle-mavlink.md#identity-and-heartbeat): MISSION_FLOAT because the legacy MISSION_ITEM
is taken, MISSION_INT, COMMAND_INT, PARAM_FLOAT, both SET_POSITION_TARGET messages, fence and
rally lists, MAVLink 2, the compass calibration (ArduCopter's DO_START_MAG_CAL) and the
personality's parameter encoding. Not claimed: FTP, SET_ATTITUDE_TARGET, terrain, flight
termination (no handler). MAVLink has no capability bit for signing. Versions follow each
stack's numbering (major << 24 | minor << 16 | patch << 8 | type); the uid is a hash of
personality and system id, so it is stable across runs and unique per vehicle. The banner is
what ArduCopter sends on boot and on PARAM_REQUEST_LIST.
"""

from __future__ import annotations

import hashlib
from dataclasses import dataclass

from pymavlink.dialects.v20 import ardupilotmega as mavlink2

from trisar_fleet.contract.personality import Personality

_COMMON = (
    mavlink2.MAV_PROTOCOL_CAPABILITY_MAVLINK2
    | mavlink2.MAV_PROTOCOL_CAPABILITY_COMMAND_INT
    | mavlink2.MAV_PROTOCOL_CAPABILITY_PARAM_FLOAT
    | mavlink2.MAV_PROTOCOL_CAPABILITY_MISSION_FLOAT
    | mavlink2.MAV_PROTOCOL_CAPABILITY_MISSION_INT
    | mavlink2.MAV_PROTOCOL_CAPABILITY_MISSION_FENCE
    | mavlink2.MAV_PROTOCOL_CAPABILITY_MISSION_RALLY
    | mavlink2.MAV_PROTOCOL_CAPABILITY_SET_POSITION_TARGET_LOCAL_NED
    | mavlink2.MAV_PROTOCOL_CAPABILITY_SET_POSITION_TARGET_GLOBAL_INT
)
CAPABILITIES = {
    Personality.ARDUCOPTER: _COMMON
    | mavlink2.MAV_PROTOCOL_CAPABILITY_PARAM_ENCODE_C_CAST
    | mavlink2.MAV_PROTOCOL_CAPABILITY_COMPASS_CALIBRATION,
    Personality.PX4: _COMMON | mavlink2.MAV_PROTOCOL_CAPABILITY_PARAM_ENCODE_BYTEWISE,
}
VERSIONS = {Personality.ARDUCOPTER: (4, 5, 7), Personality.PX4: (1, 15, 0)}
RELEASE_TYPE = mavlink2.FIRMWARE_VERSION_TYPE_OFFICIAL
BUILD_HASH = "7a5c1e3f"  # this simulator's stand-in for the firmware's git hash (8 hex digits)
FRAME_LINE = "Frame: QUAD/X"


@dataclass(frozen=True, slots=True)
class AutopilotVersion:
    """The fields of AUTOPILOT_VERSION for one vehicle."""

    capabilities: int
    flight_sw_version: int
    flight_custom_version: tuple[int, ...]
    uid: int


def sw_version(personality: Personality) -> int:
    """Return flight_sw_version as major<<24 | minor<<16 | patch<<8 | FIRMWARE_VERSION_TYPE."""
    major, minor, patch = VERSIONS[personality]
    return (major << 24) | (minor << 16) | (patch << 8) | RELEASE_TYPE


def vehicle_uid(personality: Personality, system_id: int) -> int:
    """Return a 64-bit board uid, the same every run for this personality and system id."""
    digest = hashlib.sha256(f"trisar:{personality.value}:{system_id}".encode()).digest()
    return int.from_bytes(digest[:8], "little") or 1


def autopilot_version(personality: Personality, system_id: int) -> AutopilotVersion:
    """Return what AUTOPILOT_VERSION says of this vehicle."""
    return AutopilotVersion(
        capabilities=CAPABILITIES[personality],
        flight_sw_version=sw_version(personality),
        flight_custom_version=tuple(BUILD_HASH.encode("ascii")),
        uid=vehicle_uid(personality, system_id),
    )


def banner(personality: Personality, system_id: int) -> tuple[str, ...]:
    """Return ArduCopter's banner lines (firmware, board id, frame); PX4 sends none."""
    if personality is not Personality.ARDUCOPTER:
        return ()
    major, minor, patch = VERSIONS[personality]
    return (
        f"ArduCopter V{major}.{minor}.{patch} ({BUILD_HASH})",
        f"TriSAR-SITL {vehicle_uid(personality, system_id):016X}",
        FRAME_LINE,
    )
