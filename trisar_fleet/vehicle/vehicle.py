"""The `Vehicle` facade: one JSBSim quadcopter with its autopilot, stepped in sim time.

Owns the FDM (through `fdm.QuadFdm`), the autopilot, the battery and the parameter table. Knows
nothing of sockets or wall clocks: the MAVLink endpoint calls the command methods, feeds
`gcs_heartbeat()`, drains `events` into STATUSTEXT, and calls `advance_to()` with sim time.

Timing: physics at `physics_hz` (default 200 Hz, JSBSim runs the attitude and rate loops and the
mixer there), the Python outer loops at `control_hz` (default 50 Hz). Sim time advances in whole
control periods: `advance_to(t)` stops at the last period boundary <= t.
"""

from __future__ import annotations

import math
from collections.abc import Mapping

from trisar_fleet.contract.closing import Closing
from trisar_fleet.contract.energy import EnergyModel
from trisar_fleet.contract.personality import MODE_AUTO, FlightMode, Personality, boot_mode
from trisar_fleet.contract.rates import CONTROL_HZ, DEFAULT_PHYSICS_HZ, whole_multiple
from trisar_fleet.vehicle import commands
from trisar_fleet.vehicle.autopilot import Autopilot
from trisar_fleet.vehicle.battery import Battery
from trisar_fleet.vehicle.control import clip
from trisar_fleet.vehicle.fdm import QuadFdm
from trisar_fleet.vehicle.manual_flight import Gesture
from trisar_fleet.vehicle.mission import MissionItem, MissionRefusal, MissionStore, MissionType
from trisar_fleet.vehicle.params import ParamTable
from trisar_fleet.vehicle.rc import RcStyle
from trisar_fleet.vehicle.types import (
    CommandOutcome,
    FdmSample,
    Geofence,
    NavStatus,
    PositionTarget,
    Refused,
    Severity,
    Vec3,
    VehicleEvent,
    VehicleState,
    VelocitySetpoint,
)

VehicleParams = ParamTable
"""The interface's name for the parameter table a Vehicle is built with."""
PWM_MIN = 1000  # SERVO_OUTPUT_RAW: ArduCopter's MOT_PWM_MIN / MAX
PWM_MAX = 2000
THRUST_HEADROOM = 0.85
"""Collective thrust is capped below full so the mixer keeps roll and pitch authority."""
_EPS_S = 1e-9
_SETPOINT_EVENT_GAP_S = 1.0


class Vehicle(Closing):
    """One simulated quadcopter; a context manager, `close()` releases the FDM."""

    def __init__(
        self,
        params: ParamTable | Mapping[str, float] | None = None,
        start_enu_m: Vec3 = (0.0, 0.0, 0.0),
        yaw_enu_rad: float = 0.0,
        geofence: Geofence | None = None,
        *,
        energy: EnergyModel | None = None,
        physics_hz: float = DEFAULT_PHYSICS_HZ,
        control_hz: float = CONTROL_HZ,
    ) -> None:
        """Build the vehicle resting on the ground at start_enu_m, disarmed, in MANUAL.

        params: a ParamTable to share, or a mapping of overrides onto the defaults.
        Raises ValueError for rates that do not divide, FdmError if JSBSim fails, ParamError.
        """
        self.params = params if isinstance(params, ParamTable) else ParamTable()
        if isinstance(params, Mapping):
            for name, value in params.items():
                self.params.set(name, value)
        if not whole_multiple(physics_hz, control_hz):
            raise ValueError(f"physics_hz {physics_hz} is no multiple of control_hz {control_hz}")
        self._n_sub = round(physics_hz / control_hz)
        self._fdm = QuadFdm(physics_hz)
        self.period_s = self._n_sub * self._fdm.dt_s
        self.battery = Battery(energy)
        thrust_max_n = THRUST_HEADROOM * 4.0 * self._fdm.motor_max_n
        self.autopilot = Autopilot(self.params, self._fdm.mass_kg, thrust_max_n, geofence)
        self._fcs_version = -1
        self._last_sp_event_s = -math.inf
        self.reset(start_enu_m, yaw_enu_rad)

    # ----- time ------------------------------------------------------------------------------
    @property
    def sim_time_s(self) -> float:
        """Simulated seconds since the last reset."""
        return self._k * self.period_s

    def advance_to(self, sim_time_s: float) -> None:
        """Step physics and autopilot up to sim_time_s (whole control periods; never back)."""
        if not math.isfinite(sim_time_s):
            raise ValueError(f"sim_time_s = {sim_time_s} is not finite")
        n = math.floor((sim_time_s + _EPS_S) / self.period_s) - self._k
        for _ in range(n):
            self._control_period()

    def _control_period(self) -> None:
        ap, fdm, s = self.autopilot, self._fdm, self._sample
        if self.params.version != self._fcs_version:
            v = self.params.values
            fdm.set_gains(v["ATT_P"], v["RATE_RP_P"], v["RATE_Y_P"])
            self._fcs_version = self.params.version
        cmd = ap.update(self.period_s, s, self.battery.pct)
        if ap.gesture is not None:
            self._stick_gesture(ap.gesture)
        if cmd is None:
            fdm.command(0.0, 0.0, 0.0, 0.0, armed=False)
        else:
            fdm.command(cmd.roll_rad, cmd.pitch_rad, cmd.yaw_rate_rad_s, cmd.thrust_n, armed=True)
        fdm.step(self._n_sub)
        self._k += 1
        new = fdm.sample(self._k * self.period_s)
        v0, v1 = s.vel_enu_m_s, new.vel_enu_m_s
        k = 1.0 / self.period_s
        ax, ay, az = (v1[0] - v0[0]) * k, (v1[1] - v0[1]) * k, (v1[2] - v0[2]) * k
        self._accel = (ax, ay, az)
        if ap.armed:  # |v| and |a| written out: a norm function cost two calls every period
            ve, vn, vu = v1
            speed = math.sqrt(ve * ve + vn * vn + vu * vu)
            self.battery.drain(speed, math.sqrt(ax * ax + ay * ay + az * az), self.period_s)
        self._sample = new
        ap.nav = new  # commands between periods see the state at the current time

    def _stick_gesture(self, gesture: Gesture) -> None:
        """Arm or disarm as a held stick gesture asks; a refusal is reported like a command's."""
        self.autopilot.gesture = None
        if gesture is Gesture.ARM:
            outcome = commands.arm(self.autopilot, self.battery.pct, force=False)
        else:
            outcome = commands.disarm(self.autopilot, force=False)
        reason = getattr(outcome, "reason", None)
        if reason:
            self.autopilot.emit(Severity.WARNING, reason)

    # ----- state -----------------------------------------------------------------------------
    def state(self) -> VehicleState:
        """Return the vehicle's state now; accel is the FDM velocity's last-period difference."""
        s, ap = self._sample, self.autopilot
        fields = (  # in field order (VehicleState: built with tuple.__new__)
            s.sim_time_s,
            s.pos_enu_m,
            s.vel_enu_m_s,
            self._accel,
            s.attitude_rpy_rad,
            s.body_rates_rad_s,
            self.battery.pct,
            ap.mode,
            ap.armed,
            ap.landed,
            not ap.armed and commands.prearm_failure(ap, self.battery.pct) is None,
            ap.home_enu_m,
        )
        return tuple.__new__(VehicleState, fields)

    def fdm_sample(self) -> FdmSample:
        """Return the FDM's truth at the current time (height above ground included)."""
        return self._sample

    @property
    def events(self) -> list[VehicleEvent]:
        """Drain and return the events queued since the last read (oldest first)."""
        out = self.autopilot.events
        self.autopilot.events = []
        return out

    # ----- commands --------------------------------------------------------------------------
    def arm(self, force: bool = False) -> CommandOutcome:
        """Arm the motors after the pre-arm checks; force skips them."""
        return commands.arm(self.autopilot, self.battery.pct, force)

    def disarm(self, force: bool = False) -> CommandOutcome:
        """Disarm on the ground; force cuts the motors in flight too."""
        return commands.disarm(self.autopilot, force)

    def set_mode(self, mode: FlightMode) -> CommandOutcome:
        """Change flight mode (TAKEOFF means take off to TKOFF_ALT)."""
        return commands.set_mode(self.autopilot, mode)

    def takeoff(self, alt_m: float) -> CommandOutcome:
        """Take off to alt_m above home (reports TAKEOFF while climbing)."""
        return commands.takeoff(self.autopilot, alt_m)

    def land(self) -> CommandOutcome:
        """Land where the vehicle is, then disarm."""
        return commands.set_mode(self.autopilot, FlightMode.LAND)

    def rtl(self) -> CommandOutcome:
        """Return to home at RTL_ALT and land there."""
        return commands.set_mode(self.autopilot, FlightMode.RTL)

    def set_velocity(self, sp: VelocitySetpoint) -> CommandOutcome:
        """Take a GUIDED velocity setpoint; a bad one is refused, reported and ignored."""
        bad = commands.setpoint_failure(sp, self.params.values["SP_ABSURD"])
        if bad is not None:
            self._report_bad_setpoint(bad)
            return bad
        return commands.fly_velocity(self.autopilot, sp)

    def set_target(self, target: PositionTarget) -> CommandOutcome:
        """Take a GUIDED position / velocity / acceleration target (reported like set_velocity)."""
        bad = commands.target_failure(target, self.params.values["SP_ABSURD"])
        if bad is not None:
            self._report_bad_setpoint(bad)
            return bad
        return commands.fly_target(self.autopilot, target)

    def _report_bad_setpoint(self, bad: Refused) -> None:
        """SET_POSITION_TARGET has no ACK: a bad value is reported here, at most once a second."""
        if self.sim_time_s - self._last_sp_event_s >= _SETPOINT_EVENT_GAP_S:
            self._last_sp_event_s = self.sim_time_s
            self.autopilot.emit(Severity.WARNING, bad.reason)

    def goto(self, pos_enu_m: Vec3, yaw_ned_rad: float | None = None) -> CommandOutcome:
        """Fly to a position in GUIDED and hold it there (ArduCopter's guided goto)."""
        return commands.goto(self.autopilot, pos_enu_m, yaw_ned_rad)

    def hold_at(self, pos_enu_m: Vec3, yaw_ned_rad: float | None = None) -> CommandOutcome:
        """Fly to a position in HOLD and stay there (PX4's reposition)."""
        return commands.hold_at(self.autopilot, pos_enu_m, yaw_ned_rad)

    def change_speed(self, speed_type: float, speed_m_s: float) -> CommandOutcome:
        """Change the speed of goto / AUTO (MAV_CMD_DO_CHANGE_SPEED)."""
        return commands.change_speed(self.autopilot, speed_type, speed_m_s)

    def condition_yaw(self, angle_deg: float, direction: float, relative: bool) -> CommandOutcome:
        """Turn to a heading (MAV_CMD_CONDITION_YAW)."""
        return commands.condition_yaw(self.autopilot, angle_deg, direction, relative)

    def set_home(self, pos_enu_m: Vec3 | None) -> CommandOutcome:
        """Move home; None: where the vehicle is (MAV_CMD_DO_SET_HOME)."""
        return commands.set_home(self.autopilot, pos_enu_m)

    def configure_missions(self, first_seq: int, end_in_hold: bool) -> None:
        """Personality of the mission: first flown seq (1 where seq 0 is home), end in HOLD."""
        self.autopilot.cursor.first_seq = first_seq
        self.autopilot.end_in_hold = end_in_hold
        self.autopilot.load_mission()

    def mission_items(self, mission_type: MissionType) -> tuple[MissionItem, ...]:
        """Return the stored items of one type."""
        return self.autopilot.missions.items(mission_type)

    def mission_change_denied(self, mission_type: MissionType) -> str | None:
        """Return why a list may not be changed now (its mission flies), or None."""
        refused = commands.mission_changes_denied(self.autopilot, mission_type)
        return None if refused is None else refused.reason

    def store_mission(
        self, mission_type: MissionType, items: list[MissionItem]
    ) -> MissionRefusal | None:
        """Replace one stored list after its checks; a refusal leaves it as it was."""
        return commands.store_mission(self.autopilot, mission_type, items)

    def clear_mission(self, mission_type: MissionType | None) -> MissionRefusal | None:
        """Clear one stored list, or all (None)."""
        return commands.clear_mission(self.autopilot, mission_type)

    def set_mission_current(self, seq: int) -> CommandOutcome:
        """Make mission item seq the current one."""
        return commands.set_mission_current(self.autopilot, seq)

    def start_mission(self, first_seq: int = 0) -> CommandOutcome:
        """Fly the mission in AUTO, from first_seq when > 0."""
        return commands.start_mission(self.autopilot, first_seq)

    def mission_reached(self) -> list[int]:
        """Drain the mission items reached since the last call."""
        return self.autopilot.cursor.drain_reached()

    def mission_seq(self) -> int:
        """Return the current mission item (nav_status's mission_seq, without building one)."""
        return self.autopilot.cursor.current

    def nav_status(self) -> NavStatus:
        """Return the navigation target and the mission's progress."""
        ap = self.autopilot
        cur = ap.cursor
        leg = ap.auto_leg_from if ap.mode is MODE_AUTO else None
        fields = (ap.nav_target(), leg, cur.current, len(cur.items), int(cur.state))
        return tuple.__new__(NavStatus, fields)  # built every lockstep step: see VehicleState

    def set_geofence(self, geofence: Geofence | None) -> None:
        """Replace the geofence (the mission's bounds and ceiling); None removes it."""
        self.autopilot.geofence = geofence

    # ----- RC ----------------------------------------------------------------------------------
    def configure_rc(self, personality: Personality) -> None:
        """Follow a personality's RC rules and boot mode (docs/manual-flight.md)."""
        ap = self.autopilot
        ap.rc.style = RcStyle.PX4 if personality is Personality.PX4 else RcStyle.ARDUPILOT
        ap.boot_mode = boot_mode(personality)
        if not ap.armed:
            ap.mode = ap.boot_mode

    def rc_override(self, values: list[int]) -> int:
        """Take RC_CHANNELS_OVERRIDE's channel values; return how many channels it set."""
        return self.autopilot.rc.override(values, self.sim_time_s)

    def manual_control(self, x: float, y: float, z: float, r: float) -> int:
        """Take MANUAL_CONTROL's axes onto the RCMAP channels; return how many it set."""
        ap = self.autopilot
        axes = {"pitch": x, "roll": y, "throttle": z, "yaw": r}
        channel_of = {axis: ap.stick_channel(axis) for axis in axes}
        return ap.rc.manual_control(axes, channel_of, self.sim_time_s)

    def rc_channels(self) -> list[int]:
        """Return the RC channels' PWM now (RC_CHANNELS; 0 where there is no value)."""
        return self.autopilot.rc_channels()

    def servo_outputs(self) -> list[int]:
        """Return the motors' PWM (SERVO_OUTPUT_RAW): thrust ~ throttle squared, min when idle."""
        if not self.autopilot.armed:
            return [PWM_MIN] * 4
        motor_max = self._fdm.motor_max_n
        fracs = (clip(t / motor_max, 0.0, 1.0) for t in self._fdm.motor_thrusts_n())
        return [round(PWM_MIN + math.sqrt(f) * (PWM_MAX - PWM_MIN)) for f in fracs]

    def gcs_heartbeat(self) -> None:
        """Note that the ground station was heard now (feeds the GCS-loss failsafe)."""
        notice = self.autopilot.failsafes.gcs_heartbeat(self.sim_time_s)
        if notice is not None:
            self.autopilot.emit(Severity.NOTICE, notice)

    def reset(
        self, start_enu_m: Vec3, yaw_enu_rad: float = 0.0, battery_pct: float = 100.0
    ) -> None:
        """Start over at rest on the ground at start_enu_m: disarmed, MANUAL, sim time 0."""
        if not all(math.isfinite(c) for c in (*start_enu_m, yaw_enu_rad)):
            raise ValueError(f"reset: start {start_enu_m}, yaw {yaw_enu_rad} must be finite")
        self.battery.reset(battery_pct)
        self._fdm.reset(start_enu_m, yaw_enu_rad)
        self._k = 0
        self._accel: Vec3 = (0.0, 0.0, 0.0)
        self._sample = self._fdm.sample(0.0)
        self.autopilot.boot(self._sample)
        self._last_sp_event_s = -math.inf
        self._fcs_version = -1  # the FDM re-init put the XML gains back: apply the params again

    def reboot(self) -> None:
        """Boot the autopilot again where the airframe is (a power cycle; physics runs on).

        The stored mission, fence and rally lists survive, as in ArduPilot's storage; the
        mission's progress starts over.
        """
        kept = self.autopilot.missions
        self.autopilot.missions = MissionStore()  # the one boot clears
        self.autopilot.boot(self._sample)
        self.autopilot.missions = kept
        self.autopilot.load_mission()
        self._last_sp_event_s = -math.inf

    def set_wind(self, wind_enu_m_s: Vec3) -> None:
        """Set the steady wind (air velocity, local ENU m/s) the vehicle flies in."""
        if not all(math.isfinite(c) for c in wind_enu_m_s):
            raise ValueError(f"wind {wind_enu_m_s} must be finite")
        self._fdm.set_wind(wind_enu_m_s)

    def close(self) -> None:
        """Release the FDM."""
        self._fdm.close()
