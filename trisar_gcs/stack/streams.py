"""The telemetry streams an episode's ground station turns off while it flies a launched fleet.

A launched drone publishes its state over Zenoh, which is what the episode flies on; over
MAVLink the ground station reads HEARTBEATs (liveness, mode), SYS_STATUS (may it arm) and the
answers to its commands. Everything else a vehicle streams at its default rates is packed, sent
and read for nothing: about a sixth of a lockstep vehicle-step's CPU. So, as MAVProxy and
QGroundControl set the stream rates they want on connecting, the episode's ground station asks
each vehicle with MAV_CMD_SET_MESSAGE_INTERVAL (which ArduPilot and PX4 both take) to stop these
streams for the episode, and for their default rates again when it ends
(docs/scaling.md#telemetry-streams). The commands are not waited for: a vehicle that misses one
streams on, which costs only CPU.
"""

from __future__ import annotations

from collections.abc import Iterable

from pymavlink.dialects.v20 import ardupilotmega as mavlink2

from trisar_gcs.links.mavlink_link import (
    MavlinkLink,
    default_interval_command,
    message_interval_command,
)

UNREAD_STREAMS: tuple[int, ...] = (
    mavlink2.MAVLINK_MSG_ID_GLOBAL_POSITION_INT,
    mavlink2.MAVLINK_MSG_ID_LOCAL_POSITION_NED,
    mavlink2.MAVLINK_MSG_ID_ATTITUDE,
    mavlink2.MAVLINK_MSG_ID_ATTITUDE_QUATERNION,
    mavlink2.MAVLINK_MSG_ID_GPS_RAW_INT,
    mavlink2.MAVLINK_MSG_ID_EXTENDED_SYS_STATE,
    mavlink2.MAVLINK_MSG_ID_HOME_POSITION,
    mavlink2.MAVLINK_MSG_ID_BATTERY_STATUS,
    mavlink2.MAVLINK_MSG_ID_VFR_HUD,
    mavlink2.MAVLINK_MSG_ID_POSITION_TARGET_LOCAL_NED,
    mavlink2.MAVLINK_MSG_ID_POSITION_TARGET_GLOBAL_INT,
    mavlink2.MAVLINK_MSG_ID_MISSION_CURRENT,
    mavlink2.MAVLINK_MSG_ID_RC_CHANNELS,
    mavlink2.MAVLINK_MSG_ID_SERVO_OUTPUT_RAW,
    mavlink2.MAVLINK_MSG_ID_EKF_STATUS_REPORT,
    mavlink2.MAVLINK_MSG_ID_NAV_CONTROLLER_OUTPUT,
)
"""ArduCopter's and PX4's default GCS-link streams but HEARTBEAT (not a stream) and SYS_STATUS."""


def quiet_streams(links: Iterable[MavlinkLink]) -> None:
    """Ask every vehicle to stop the streams the episode does not read."""
    for link in links:
        for msg_id in UNREAD_STREAMS:
            link.send_command(message_interval_command(msg_id, 0.0))


def restore_streams(links: Iterable[MavlinkLink]) -> None:
    """Ask every vehicle to stream them at its default rates again."""
    for link in links:
        for msg_id in UNREAD_STREAMS:
            link.send_command(default_interval_command(msg_id))
