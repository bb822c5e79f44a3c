"""AUTOPILOT_VERSION claims exactly what the endpoint handles; versions, uid and the banner."""

from __future__ import annotations

import pytest
from pymavlink.dialects.v20 import ardupilotmega as mavlink2

from trisar_fleet.contract.personality import Personality
from trisar_fleet.mavlink import capabilities as caps
from trisar_fleet.mavlink.calibration import Calibrations
from trisar_fleet.mavlink.endpoint import MavlinkEndpoint

# capability bit -> the message the endpoint must handle for the claim to be true
NEEDS_MESSAGE = {
    "MISSION_FLOAT": "MISSION_ITEM",
    "MISSION_INT": "MISSION_ITEM_INT",
    "COMMAND_INT": "COMMAND_INT",
    "PARAM_FLOAT": "PARAM_SET",
    "SET_POSITION_TARGET_LOCAL_NED": "SET_POSITION_TARGET_LOCAL_NED",
    "SET_POSITION_TARGET_GLOBAL_INT": "SET_POSITION_TARGET_GLOBAL_INT",
    "SET_ATTITUDE_TARGET": "SET_ATTITUDE_TARGET",
    "FTP": "FILE_TRANSFER_PROTOCOL",
    "TERRAIN": "TERRAIN_DATA",
    "MISSION_FENCE": "MISSION_COUNT",
    "MISSION_RALLY": "MISSION_COUNT",
}


def _claimed(personality: Personality, name: str) -> bool:
    bit = getattr(mavlink2, f"MAV_PROTOCOL_CAPABILITY_{name}")
    return bool(caps.CAPABILITIES[personality] & bit)


@pytest.mark.parametrize("personality", list(Personality))
@pytest.mark.parametrize("name", sorted(NEEDS_MESSAGE))
def test_a_capability_is_claimed_exactly_when_its_message_is_handled(
    personality: Personality, name: str
) -> None:
    handled = NEEDS_MESSAGE[name] in MavlinkEndpoint._HANDLERS
    assert _claimed(personality, name) == handled


@pytest.mark.parametrize("personality", list(Personality))
def test_compass_calibration_is_claimed_where_mag_cal_is_handled(personality: Personality) -> None:
    cal = Calibrations(
        personality,
        mavlink2.MAVLink(None),
        send=lambda m: None,
        statustext=lambda s, t: None,
        state=lambda: None,  # type: ignore[arg-type, return-value]
        reboot=lambda: None,
    )
    handled = mavlink2.MAV_CMD_DO_START_MAG_CAL in cal.handlers
    assert _claimed(personality, "COMPASS_CALIBRATION") == handled
    assert _claimed(personality, "MAVLINK2")
    assert not _claimed(personality, "FLIGHT_TERMINATION")


def test_versions_follow_each_stacks_numbering() -> None:
    ardu = caps.sw_version(Personality.ARDUCOPTER)
    px4 = caps.sw_version(Personality.PX4)
    assert (ardu >> 24, ardu >> 16 & 0xFF, ardu >> 8 & 0xFF, ardu & 0xFF) == (4, 5, 7, 255)
    assert (px4 >> 24, px4 >> 16 & 0xFF, px4 >> 8 & 0xFF, px4 & 0xFF) == (1, 15, 0, 255)
    v = caps.autopilot_version(Personality.ARDUCOPTER, 1)
    assert bytes(v.flight_custom_version).decode() == caps.BUILD_HASH and len(caps.BUILD_HASH) == 8


def test_uid_is_stable_and_unique_per_vehicle() -> None:
    uids = {caps.vehicle_uid(p, s) for p in Personality for s in range(1, 51)}
    assert len(uids) == 100 and 0 not in uids
    assert caps.vehicle_uid(Personality.PX4, 3) == caps.vehicle_uid(Personality.PX4, 3)
    assert all(u < 2**64 for u in uids)


def test_banner_is_arducopters_and_px4_has_none() -> None:
    lines = caps.banner(Personality.ARDUCOPTER, 2)
    assert lines[0] == f"ArduCopter V4.5.7 ({caps.BUILD_HASH})"
    assert f"{caps.vehicle_uid(Personality.ARDUCOPTER, 2):016X}" in lines[1]
    assert lines[-1] == "Frame: QUAD/X"
    assert all(len(line) <= 50 for line in lines)  # one STATUSTEXT each
    assert caps.banner(Personality.PX4, 2) == ()
