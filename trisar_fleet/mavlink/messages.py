"""Telemetry messages built from a VehicleState, at the wire's units and scalings.

Local ENU about the mission origin inside, NED and WGS-84 on the wire, converted only through
trisar_fleet.contract.frames. time_boot_ms is sim time. Sensor bits in SYS_STATUS are honest: the
GPS and the attitude estimate report healthy from the first time the vehicle is ready to arm (its
simulated settling time after boot or reset) and stay so; MAV_SYS_STATUS_PREARM_CHECK is set only
while it is ready to arm. EKF_STATUS_REPORT (ArduCopter) follows the same latch: attitude and
constant-position mode before, every velocity and position flag (DroneKit's EKF_PRED_POS_HORIZ_ABS
for is_armable) after. Navigation messages (NAV_CONTROLLER_OUTPUT, POSITION_TARGET_*,
MISSION_CURRENT) read the NavStatus of the endpoint's last pass, taken when one first needs it.

Each builder returns the message's fields in pymavlink's constructor order (`Fields`): the
endpoint packs streamed telemetry from them with pre-built layouts (layouts.py), and `build`
makes the pymavlink message where one is wanted.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

from pymavlink.dialects.v20 import ardupilotmega as mavlink2

from trisar_fleet.contract.frames import GeodeticOrigin, Vec3, enu_to_geodetic, enu_to_ned
from trisar_fleet.contract.personality import MODE_GUIDED, FlightMode, ModeTable, Personality
from trisar_fleet.mavlink import rc
from trisar_fleet.mavlink import schedule as ids
from trisar_fleet.mavlink.capabilities import autopilot_version
from trisar_fleet.vehicle.control import clip
from trisar_fleet.vehicle.position import cross_track_m
from trisar_fleet.vehicle.types import NavStatus, VehicleState

Message = mavlink2.MAVLink_message
Fields = tuple[Any, ...]
"""A message's fields in pymavlink's constructor (and `*_encode`) order."""

_SENSORS_ALWAYS = (
    mavlink2.MAV_SYS_STATUS_SENSOR_3D_GYRO
    | mavlink2.MAV_SYS_STATUS_SENSOR_3D_ACCEL
    | mavlink2.MAV_SYS_STATUS_SENSOR_3D_MAG
    | mavlink2.MAV_SYS_STATUS_SENSOR_ABSOLUTE_PRESSURE
    | mavlink2.MAV_SYS_STATUS_SENSOR_BATTERY
)
_SENSORS_SETTLED = mavlink2.MAV_SYS_STATUS_SENSOR_GPS | mavlink2.MAV_SYS_STATUS_AHRS
_CONTROL_ARMED = (
    mavlink2.MAV_SYS_STATUS_SENSOR_ANGULAR_RATE_CONTROL
    | mavlink2.MAV_SYS_STATUS_SENSOR_ATTITUDE_STABILIZATION
    | mavlink2.MAV_SYS_STATUS_SENSOR_Z_ALTITUDE_CONTROL
    | mavlink2.MAV_SYS_STATUS_SENSOR_XY_POSITION_CONTROL
    | mavlink2.MAV_SYS_STATUS_SENSOR_MOTOR_OUTPUTS
)
_PRESENT = _SENSORS_ALWAYS | _SENSORS_SETTLED | _CONTROL_ARMED

VELOCITY_ONLY_MASK = 0x0DC7  # ignore position, acceleration, yaw, yaw rate (ArduPilot doc: 3527)
POSITION_ONLY_MASK = 0x0DF8  # ignore velocity, acceleration, yaw, yaw rate (ArduPilot doc: 3576)
EKF_SETTLED_FLAGS = (
    mavlink2.EKF_ATTITUDE
    | mavlink2.EKF_VELOCITY_HORIZ
    | mavlink2.EKF_VELOCITY_VERT
    | mavlink2.EKF_POS_HORIZ_REL
    | mavlink2.EKF_POS_HORIZ_ABS
    | mavlink2.EKF_POS_VERT_ABS
    | mavlink2.EKF_PRED_POS_HORIZ_REL
    | mavlink2.EKF_PRED_POS_HORIZ_ABS
)
EKF_SETTLING_FLAGS = mavlink2.EKF_ATTITUDE | mavlink2.EKF_CONST_POS_MODE
EKF_SETTLED_VARIANCE = 0.05
NO_NAV = NavStatus(None, None, 0, 0, 1)
MISSION_MODE_IN_MISSION = 1
MISSION_MODE_SUSPENDED = 2

BATTERY_FULL_V = 16.8  # 4S LiPo, the scale SYS_STATUS and BATTERY_STATUS report on
BATTERY_EMPTY_V = 14.0
GPS_HDOP_E2 = 80
GPS_VDOP_E2 = 120
GPS_SATELLITES = 12
HEARTBEAT_MAVLINK_VERSION = 3  # HEARTBEAT.mavlink_version, as pymavlink's encoder fills it
_UINT16_MAX = 65535
_INT16_MAX = 32767


def quaternion_from_rpy(roll: float, pitch: float, yaw: float) -> tuple[float, ...]:
    """Return (w, x, y, z) of aviation roll-pitch-yaw (Z-Y-X) Euler angles, body to NED."""
    cr, sr = math.cos(roll / 2), math.sin(roll / 2)
    cp, sp = math.cos(pitch / 2), math.sin(pitch / 2)
    cy, sy = math.cos(yaw / 2), math.sin(yaw / 2)
    return (
        cr * cp * cy + sr * sp * sy,
        sr * cp * cy - cr * sp * sy,
        cr * sp * cy + sr * cp * sy,
        cr * cp * sy - sr * sp * cy,
    )


def battery_voltage_v(battery_pct: float) -> float:
    """Return the pack voltage the percentage stands for (linear between empty and full)."""
    frac = clip(battery_pct, 0.0, 100.0) / 100.0
    return BATTERY_EMPTY_V + frac * (BATTERY_FULL_V - BATTERY_EMPTY_V)


@dataclass(frozen=True, slots=True)
class Identity:
    """Who the vehicle is on the wire."""

    system_id: int
    personality: Personality
    modes: ModeTable
    origin: GeodeticOrigin


def landed_state(state: VehicleState) -> int:
    """Return EXTENDED_SYS_STATE.landed_state (MAVSDK's in_air reads it)."""
    if state.landed:
        if state.armed and state.mode is FlightMode.TAKEOFF:
            return mavlink2.MAV_LANDED_STATE_TAKEOFF
        return mavlink2.MAV_LANDED_STATE_ON_GROUND
    if state.mode is FlightMode.TAKEOFF:
        return mavlink2.MAV_LANDED_STATE_TAKEOFF
    if state.mode is FlightMode.LAND:
        return mavlink2.MAV_LANDED_STATE_LANDING
    return mavlink2.MAV_LANDED_STATE_IN_AIR


NO_TARGET_NED: tuple[Vec3, float] = ((0.0, 0.0, 0.0), float("nan"))
"""POSITION_TARGET_LOCAL_NED before any setpoint was flown: zero velocity, no yaw."""


class MessageBuilder:
    """Builds each streamed message of one vehicle; `fields(msg_id, state)` dispatches."""

    def __init__(self, identity: Identity) -> None:
        self._id = identity
        self.target_ned: tuple[Vec3, float] = NO_TARGET_NED
        self._nav = NO_NAV
        self._nav_source: Callable[[], NavStatus] | None = None
        self.rc = rc.NO_RC  # the endpoint hands the channels over when they are due
        self.settled = False  # GPS fix and attitude estimate converged (latched; reset clears)
        self._builders = {
            ids.HEARTBEAT: self.heartbeat,
            ids.SYS_STATUS: self.sys_status,
            ids.GLOBAL_POSITION_INT: self.global_position_int,
            ids.LOCAL_POSITION_NED: self.local_position_ned,
            ids.ATTITUDE: self.attitude,
            ids.ATTITUDE_QUATERNION: self.attitude_quaternion,
            ids.GPS_RAW_INT: self.gps_raw_int,
            ids.BATTERY_STATUS: self.battery_status,
            ids.EXTENDED_SYS_STATE: self.extended_sys_state,
            ids.HOME_POSITION: self.home_position,
            ids.VFR_HUD: self.vfr_hud,
            ids.POSITION_TARGET_LOCAL_NED: self.position_target_local_ned,
            ids.AUTOPILOT_VERSION: self.autopilot_version,
            ids.POSITION_TARGET_GLOBAL_INT: self.position_target_global_int,
            ids.MISSION_CURRENT: self.mission_current,
            ids.EKF_STATUS_REPORT: self.ekf_status_report,
            ids.NAV_CONTROLLER_OUTPUT: self.nav_controller_output,
            ids.RC_CHANNELS: lambda s: rc.rc_channels(_ms(s), self.rc),
            ids.SERVO_OUTPUT_RAW: lambda s: rc.servo_output_raw(_us(s), self.rc),
        }

    def can_build(self, msg_id: int) -> bool:
        """Return whether REQUEST_MESSAGE for this id can be answered."""
        return msg_id in self._builders

    @property
    def nav(self) -> NavStatus:
        """Return the nav status of the last pass (asked of its source when first needed)."""
        self.fix_nav()
        return self._nav

    @nav.setter
    def nav(self, nav: NavStatus) -> None:
        self._nav, self._nav_source = nav, None

    def nav_from(self, source: Callable[[], NavStatus]) -> None:
        """Take the pass's nav status from `source` the first time a message needs it.

        Most passes send nothing that shows it (MISSION_CURRENT, NAV_CONTROLLER_OUTPUT and the
        POSITION_TARGETs are due a few times a second), so most never build one. The source
        must not change before that first use or `fix_nav`.
        """
        self._nav_source = source

    def fix_nav(self) -> None:
        """Take a deferred nav status now, before anything can change what it describes."""
        if self._nav_source is not None:
            self._nav = self._nav_source()
            self._nav_source = None

    def restart(self) -> None:
        """Forget what the last episode latched (sensor settling, the flown target)."""
        self.settled = False
        self.target_ned = NO_TARGET_NED
        self.nav = NO_NAV

    def fields(self, msg_id: int, state: VehicleState) -> Fields:
        """Return the fields of message `msg_id` describing `state` (KeyError: not built here)."""
        return self._builders[msg_id](state)

    def build(self, msg_id: int, state: VehicleState) -> Message:
        """Return message `msg_id` describing `state` as a pymavlink message."""
        return mavlink2.mavlink_map[msg_id](*self.fields(msg_id, state))

    def _settled(self, state: VehicleState) -> bool:
        """Sensors count as converged from the first time the vehicle was ready or armed."""
        self.settled = self.settled or state.ready_to_arm or state.armed
        return self.settled

    def heartbeat(self, state: VehicleState) -> Fields:
        """HEARTBEAT: quad, personality's autopilot, custom mode from the mode table."""
        base = mavlink2.MAV_MODE_FLAG_CUSTOM_MODE_ENABLED | mavlink2.MAV_MODE_FLAG_STABILIZE_ENABLED
        if state.mode is MODE_GUIDED:
            base |= mavlink2.MAV_MODE_FLAG_GUIDED_ENABLED
        if state.armed:
            base |= mavlink2.MAV_MODE_FLAG_SAFETY_ARMED
        status = mavlink2.MAV_STATE_ACTIVE if state.armed else mavlink2.MAV_STATE_STANDBY
        return (
            mavlink2.MAV_TYPE_QUADROTOR,
            self._id.personality.mav_autopilot,
            base,
            self._id.modes.custom_mode(state.mode),
            status,
            HEARTBEAT_MAVLINK_VERSION,
        )

    def sys_status(self, state: VehicleState) -> Fields:
        """SYS_STATUS with honest sensor bits and the pre-arm bit once ready to arm."""
        enabled = _SENSORS_ALWAYS | _SENSORS_SETTLED | (_CONTROL_ARMED if state.armed else 0)
        health = _SENSORS_ALWAYS | _CONTROL_ARMED
        if self._settled(state):
            health |= _SENSORS_SETTLED
        if state.ready_to_arm:
            health |= mavlink2.MAV_SYS_STATUS_PREARM_CHECK
        mv = round(battery_voltage_v(state.battery_pct) * 1000)
        return (_PRESENT, enabled, health, 0, mv, -1, _pct(state.battery_pct), 0, 0, 0, 0, 0, 0)

    def _geodetic(self, pos_enu_m: Vec3) -> tuple[int, int, int]:
        lat, lon, alt = enu_to_geodetic(pos_enu_m, self._id.origin)
        return round(lat * 1e7), round(lon * 1e7), round(alt * 1000)

    def global_position_int(self, state: VehicleState) -> Fields:
        """GLOBAL_POSITION_INT: WGS-84 position, altitude above home, NED velocity in cm/s."""
        lat, lon, alt_mm = self._geodetic(state.pos_enu_m)
        vn, ve, vd = enu_to_ned(state.vel_enu_m_s)
        rel_mm = round((state.pos_enu_m[2] - state.home_enu_m[2]) * 1000)
        return (_ms(state), lat, lon, alt_mm, rel_mm, _cm(vn), _cm(ve), _cm(vd), _cdeg(state))

    def local_position_ned(self, state: VehicleState) -> Fields:
        """LOCAL_POSITION_NED about the mission origin."""
        x, y, z = enu_to_ned(state.pos_enu_m)
        vx, vy, vz = enu_to_ned(state.vel_enu_m_s)
        return (_ms(state), x, y, z, vx, vy, vz)

    def attitude(self, state: VehicleState) -> Fields:
        """ATTITUDE: roll, pitch, yaw (NED) and body rates."""
        r, p, y = state.attitude_rpy_rad
        return (_ms(state), r, p, y, *state.body_rates_rad_s)

    def attitude_quaternion(self, state: VehicleState) -> Fields:
        """ATTITUDE_QUATERNION: the same attitude as (w, x, y, z)."""
        q = quaternion_from_rpy(*state.attitude_rpy_rad)
        return (_ms(state), *q, *state.body_rates_rad_s)

    def gps_raw_int(self, state: VehicleState) -> Fields:
        """GPS_RAW_INT: a 3D fix once settled, none before."""
        settled = self._settled(state)
        fix = mavlink2.GPS_FIX_TYPE_3D_FIX if settled else mavlink2.GPS_FIX_TYPE_NO_FIX
        lat, lon, alt_mm = self._geodetic(state.pos_enu_m)
        speed = math.hypot(state.vel_enu_m_s[0], state.vel_enu_m_s[1])
        cog = math.degrees(math.atan2(state.vel_enu_m_s[0], state.vel_enu_m_s[1])) % 360.0
        return (
            round(state.sim_time_s * 1e6),
            fix,
            lat,
            lon,
            alt_mm,
            GPS_HDOP_E2,
            GPS_VDOP_E2,
            _cm(speed),
            round(cog * 100) % 36000,
            GPS_SATELLITES if settled else 0,
        )

    def battery_status(self, state: VehicleState) -> Fields:
        """BATTERY_STATUS: pack voltage in cell 0, remaining percent."""
        cells = [round(battery_voltage_v(state.battery_pct) * 1000)] + [_UINT16_MAX] * 9
        return (
            0,
            mavlink2.MAV_BATTERY_FUNCTION_ALL,
            mavlink2.MAV_BATTERY_TYPE_LIPO,
            _INT16_MAX,
            cells,
            -1,
            -1,
            -1,
            _pct(state.battery_pct),
        )

    def extended_sys_state(self, state: VehicleState) -> Fields:
        """EXTENDED_SYS_STATE: the landed state."""
        return (mavlink2.MAV_VTOL_STATE_UNDEFINED, landed_state(state))

    def home_position(self, state: VehicleState) -> Fields:
        """HOME_POSITION: where RTL returns, geodetic and local NED."""
        lat, lon, alt_mm = self._geodetic(state.home_enu_m)
        x, y, z = enu_to_ned(state.home_enu_m)
        return (
            lat,
            lon,
            alt_mm,
            x,
            y,
            z,
            [1.0, 0.0, 0.0, 0.0],
            0.0,
            0.0,
            0.0,
            round(state.sim_time_s * 1e6),
        )

    def vfr_hud(self, state: VehicleState) -> Fields:
        """VFR_HUD: ground speed, heading, AMSL altitude, climb rate (no throttle estimate)."""
        ve, vn, vu = state.vel_enu_m_s
        speed = math.hypot(ve, vn)
        alt = enu_to_geodetic(state.pos_enu_m, self._id.origin)[2]
        return (speed, speed, round(_heading_deg(state)) % 360, 0, alt, vu)

    def position_target_local_ned(self, state: VehicleState) -> Fields:
        """POSITION_TARGET_LOCAL_NED: the position flown to, else the last velocity target."""
        target = self.nav.target_enu_m
        if target is not None:
            x, y, z = enu_to_ned(target)
            return (
                _ms(state), mavlink2.MAV_FRAME_LOCAL_NED, POSITION_ONLY_MASK,
                x, y, z, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0,
            )  # fmt: skip
        (vx, vy, vz), yaw = self.target_ned
        mask = VELOCITY_ONLY_MASK if math.isnan(yaw) else VELOCITY_ONLY_MASK & ~1024
        return (
            _ms(state),
            mavlink2.MAV_FRAME_LOCAL_NED,
            mask,
            0.0,
            0.0,
            0.0,
            vx,
            vy,
            vz,
            0.0,
            0.0,
            0.0,
            0.0 if math.isnan(yaw) else yaw,
            0.0,
        )

    def position_target_global_int(self, state: VehicleState) -> Fields:
        """POSITION_TARGET_GLOBAL_INT: the position flown to (AMSL), else the velocity target."""
        target = self.nav.target_enu_m
        if target is None:
            (vx, vy, vz), _ = self.target_ned
            return (
                _ms(state), mavlink2.MAV_FRAME_GLOBAL_INT, VELOCITY_ONLY_MASK,
                0, 0, 0.0, vx, vy, vz, 0.0, 0.0, 0.0, 0.0, 0.0,
            )  # fmt: skip
        lat, lon, alt_mm = self._geodetic(target)
        return (
            _ms(state), mavlink2.MAV_FRAME_GLOBAL_INT, POSITION_ONLY_MASK,
            lat, lon, alt_mm / 1000.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0,
        )  # fmt: skip

    def mission_current(self, state: VehicleState) -> Fields:
        """MISSION_CURRENT: the current item, the total (home excluded for ArduCopter), state."""
        nav = self.nav
        home_slot = 1 if self._id.personality is Personality.ARDUCOPTER else 0
        total = nav.mission_total - home_slot if nav.mission_total > home_slot else _UINT16_MAX
        seq = min(nav.mission_seq, max(nav.mission_total - 1, 0))
        mode = MISSION_MODE_IN_MISSION if state.mode is FlightMode.AUTO else MISSION_MODE_SUSPENDED
        return (seq, total, nav.mission_state, mode)

    def ekf_status_report(self, state: VehicleState) -> Fields:
        """EKF_STATUS_REPORT: honest flags (module doc) and small variances once settled."""
        settled = self._settled(state)
        flags = EKF_SETTLED_FLAGS if settled else EKF_SETTLING_FLAGS
        var = EKF_SETTLED_VARIANCE if settled else 1.0
        return (flags, var, var, var, var, 0.0)

    def nav_controller_output(self, state: VehicleState) -> Fields:
        """NAV_CONTROLLER_OUTPUT: attitude, bearing and distance to the target, track error."""
        roll, pitch, _ = state.attitude_rpy_rad
        target, leg = self.nav.target_enu_m, self.nav.leg_from_enu_m
        heading = round(_heading_deg(state))
        bearing, dist, alt_err, xtrack = heading, 0.0, 0.0, 0.0
        if target is not None:
            de, dn = target[0] - state.pos_enu_m[0], target[1] - state.pos_enu_m[1]
            dist = math.hypot(de, dn)
            bearing = round(math.degrees(math.atan2(de, dn))) if dist > 0.1 else heading
            alt_err = target[2] - state.pos_enu_m[2]
            if leg is not None:
                xtrack = cross_track_m(state.pos_enu_m, leg, target)
        return (
            math.degrees(roll), math.degrees(pitch), bearing, bearing,
            min(round(dist), _UINT16_MAX), alt_err, 0.0, xtrack,
        )  # fmt: skip

    def autopilot_version(self, state: VehicleState) -> Fields:
        """AUTOPILOT_VERSION: capability bits, version and uid (capabilities.py)."""
        v = autopilot_version(self._id.personality, self._id.system_id)
        custom = list(v.flight_custom_version)
        return (v.capabilities, v.flight_sw_version, 0, 0, 0, custom, [0] * 8, [0] * 8, 0, 0, v.uid)


def _ms(state: VehicleState) -> int:
    return int(state.sim_time_s * 1000) & 0xFFFFFFFF


def _us(state: VehicleState) -> int:
    return round(state.sim_time_s * 1e6)


def _cm(v_m_s: float) -> int:
    return clip(round(v_m_s * 100), -32768, 32767)


def _pct(battery_pct: float) -> int:
    return round(clip(battery_pct, 0.0, 100.0))


def _heading_deg(state: VehicleState) -> float:
    return math.degrees(state.attitude_rpy_rad[2]) % 360.0


def _cdeg(state: VehicleState) -> int:
    return round(_heading_deg(state) * 100) % 36000
