"""The onboard autopilot: flight modes, navigation targets, land detection, failsafe actions.

Pure and stepped in sim time: each control period it takes the FDM's truth (`FdmSample`) and the
battery charge, and returns the inner loops' setpoints (`AttitudeCommand`) or None for motors
stopped or idling on the ground. Commands (arm, modes, takeoff, setpoints) are checked by
`trisar_fleet.vehicle.commands`, which drives the transitions defined here.

Chain: mode -> (position target -> shaped approach, `position`) -> velocity setpoint (ENU) -> PI
-> acceleration -> roll, pitch, thrust; heading hold or yaw rate -> body yaw rate. Velocity
setpoints fly the velocity loop directly, exactly as before position control existed; position
targets (GUIDED), goto (HOLD with a reposition target), AUTO waypoints and RTL to a rally point
go through the shaped approach. AUTO itself is `auto_flight.AutoFlight`.

Takeoff semantics: `takeoff()` reports TAKEOFF while climbing; at
the altitude the vehicle goes back to GUIDED (holding until a setpoint arrives) when it was
GUIDED before, otherwise to HOLD (PX4's AUTO.TAKEOFF -> AUTO.LOITER).
"""

from __future__ import annotations

import enum
import logging
import math

from trisar_fleet.contract.frames import wrap_pi
from trisar_fleet.contract.personality import (
    MODE_AUTO,
    MODE_GUIDED,
    MODE_HOLD,
    MODE_LAND,
    MODE_RTL,
    MODE_TAKEOFF,
    STICK_MODES,
    FlightMode,
)
from trisar_fleet.vehicle.auto import MissionState, SpeedOverride
from trisar_fleet.vehicle.auto_flight import AutoFlight
from trisar_fleet.vehicle.control import (
    AttitudeCommand,
    Gains,
    VelocityController,
    accel_to_attitude,
    clip,
    limit_norm2,
    sqrt_speed,
    yaw_rate_to_hold,
)
from trisar_fleet.vehicle.failsafe import FailsafeMonitor, FailsafeTrigger, Fence
from trisar_fleet.vehicle.fence import CombinedFence, FenceZone, zones_of
from trisar_fleet.vehicle.manual_flight import ManualFlight
from trisar_fleet.vehicle.mission import MissionType
from trisar_fleet.vehicle.params import FailsafeAction, ParamTable
from trisar_fleet.vehicle.position import ApproachLimits
from trisar_fleet.vehicle.types import (
    FdmSample,
    Geofence,
    GuidedSetpoint,
    PositionTarget,
    Severity,
    Vec3,
    VehicleEvent,
)

logger = logging.getLogger(__name__)

LIFTOFF_AGL_M = 0.3
TOUCHDOWN_AGL_M = 0.15
TOUCHDOWN_VZ_M_S = 0.3
TOUCHDOWN_S = 0.4
BRAKED_SPEED_M_S = 0.3
Z_LEASH_M = 2.0
ARRIVED_M = 0.5
_ACTION_MODE = {
    FailsafeAction.HOLD: FlightMode.HOLD,
    FailsafeAction.RTL: FlightMode.RTL,
    FailsafeAction.LAND: FlightMode.LAND,
}
_MODE_RANK = {FlightMode.HOLD: 1, FlightMode.RTL: 2, FlightMode.LAND: 3}


class RtlPhase(enum.Enum):
    """Where a return to home is: climbing, flying back, descending."""

    CLIMB = "climb"
    RETURN = "return"
    LAND = "land"


class Autopilot(AutoFlight, ManualFlight):
    """Mode state machine and navigation of one vehicle; mutable, owned by `Vehicle`."""

    def __init__(
        self,
        params: ParamTable,
        mass_kg: float,
        thrust_max_n: float,
        geofence: Geofence | None = None,
    ) -> None:
        self.params = params
        self.mass_kg = mass_kg
        self.thrust_max_n = thrust_max_n
        self.geofence = geofence
        self.failsafes = FailsafeMonitor()
        self.events: list[VehicleEvent] = []
        self._vel_ctrl = VelocityController()
        self._init_auto()
        self._init_manual()
        self._gains_version = -1
        self.gains = self._read_gains()
        self.nav = FdmSample(
            0.0, (0.0, 0.0, 0.0), (0.0, 0.0, 0.0), (0.0, 0.0, 0.0), (0.0, 0.0, 0.0), 0.0
        )
        self.boot(self.nav)

    # ----- lifecycle -------------------------------------------------------------------------
    def boot(self, nav: FdmSample) -> None:
        """Start over as after power-up: disarmed, boot mode, home here, nothing latched."""
        self.nav = nav
        self.boot_time_s = nav.sim_time_s
        self.mode = self.boot_mode
        self.armed = False
        self.landed = True
        self.home_enu_m: Vec3 = nav.pos_enu_m
        self.failsafes.reset()
        self._vel_ctrl.reset()
        self._sp: GuidedSetpoint | None = None
        self.last_sp_s = nav.sim_time_s
        self.guided_speed = SpeedOverride()
        self._goto: Vec3 | None = None  # HOLD flying to a reposition target
        self._accel_ff: Vec3 | None = None
        self._accel_vel: Vec3 | None = None  # acceleration-only targets, integrated
        self._rtl_xy = (nav.pos_enu_m[0], nav.pos_enu_m[1])
        self._zones: tuple[FenceZone, ...] = ()
        self._zones_version = -1
        self._boot_auto()
        self._boot_manual()
        self._guided_braking = False
        self._after_takeoff = FlightMode.HOLD
        self._takeoff_z = 0.0
        self._rtl_phase = RtlPhase.CLIMB
        self._rtl_z = 0.0
        self._ground_s = 0.0
        self._touch_s = 0.0
        self._latch_targets()

    def emit(self, severity: Severity, text: str) -> None:
        """Queue an event for STATUSTEXT and log it."""
        self.events.append(VehicleEvent(self.nav.sim_time_s, severity, text))
        level = logging.INFO if severity >= Severity.NOTICE else logging.WARNING
        logger.log(level, "t=%.2f %s", self.nav.sim_time_s, text)

    @property
    def yaw_ned_rad(self) -> float:
        """Current heading, NED radians."""
        return self.nav.attitude_rpy_rad[2]

    def _latch_targets(self) -> None:
        """Brake and hold: xy latched once slow, z where the climb rate demand is continuous.

        The altitude target sits vz / POS_Z_P ahead, where the P law asks for the current climb
        rate, so the vehicle slows smoothly instead of overshooting and coming back.
        """
        self._hold_xy: tuple[float, float] | None = None
        self._z_target = self._stopping_z()
        self._yaw_target = self.yaw_ned_rad

    def _stopping_z(self) -> float:
        """Return the altitude vz / POS_Z_P ahead, where the P law asks for the current vz."""
        p = self.params.values["POS_Z_P"]
        return self.nav.pos_enu_m[2] + (self.nav.vel_enu_m_s[2] / p if p > 0 else 0.0)

    # ----- transitions (checked by commands.py) ----------------------------------------------
    def enter_mode(self, mode: FlightMode, why: str = "") -> None:
        """Switch mode and set up its targets; no checks here."""
        if mode is self.mode and mode is not FlightMode.RTL:
            return
        if self.mode is FlightMode.AUTO and self.cursor.state is MissionState.ACTIVE:
            self.cursor.state = MissionState.PAUSED
        self.mode = mode
        self._latch_targets()
        self._guided_braking = False
        self._goto = None
        self._pos_ctrl.reset(self.nav.vel_enu_m_s)
        if mode is FlightMode.GUIDED:
            self._sp = None
        if mode is FlightMode.RTL:
            self._start_rtl()
        if mode is FlightMode.AUTO:
            self._enter_auto()
        self.emit(Severity.INFO, f"Mode {mode.name}" + (f" ({why})" if why else ""))

    def set_armed(self, armed: bool, why: str) -> None:
        """Arm (home here, integrators cleared, heading held) or disarm (motors stop)."""
        if armed == self.armed:
            return
        self.armed = armed
        self._ground_s = 0.0
        self._vel_ctrl.reset()
        if armed:
            self.home_enu_m = self.nav.pos_enu_m
            self._latch_targets()
        self.emit(Severity.INFO, ("Armed" if armed else "Disarmed") + f" ({why})")

    def start_takeoff(self, alt_m: float) -> None:
        """Climb to alt_m above home, reporting TAKEOFF; then GUIDED or HOLD (module doc)."""
        guided = self.mode is FlightMode.GUIDED
        self._after_takeoff = FlightMode.GUIDED if guided else FlightMode.HOLD
        self._takeoff_z = self.home_enu_m[2] + alt_m
        self.enter_mode(FlightMode.TAKEOFF, f"to {alt_m:.1f} m")
        self._hold_xy = (self.nav.pos_enu_m[0], self.nav.pos_enu_m[1])

    def accept_setpoint(self, sp: GuidedSetpoint) -> None:
        """Take a checked GUIDED setpoint; it restarts the setpoint timeout."""
        if self._guided_braking:
            self.emit(Severity.INFO, "Guided: setpoints resumed")
        if isinstance(sp, PositionTarget) and not isinstance(self._sp, PositionTarget):
            self._pos_ctrl.reset(self.nav.vel_enu_m_s)
            self._accel_vel = None
        self._sp = sp
        self.last_sp_s = self.nav.sim_time_s
        self._guided_braking = False
        self._hold_xy = None
        if sp.yaw_enu_rad is None and sp.yaw_rate_rad_s is None:
            return
        if sp.yaw_enu_rad is not None:
            self._yaw_target = wrap_pi(math.pi / 2.0 - sp.yaw_enu_rad)

    @property
    def guided_take_off(self) -> bool:
        """Return whether the current take-off goes back to GUIDED when done."""
        return self.mode is FlightMode.TAKEOFF and self._after_takeoff is FlightMode.GUIDED

    def hold_at(self, target_enu_m: Vec3, yaw_ned_rad: float | None) -> None:
        """Fly to target_enu_m in HOLD and stay there (PX4's reposition); no checks here."""
        if self.mode is not FlightMode.HOLD:
            self.enter_mode(FlightMode.HOLD, "reposition")
        self._goto = target_enu_m
        if yaw_ned_rad is not None:
            self._yaw_target = yaw_ned_rad

    def set_yaw_target(self, yaw_ned_rad: float) -> None:
        """Turn to a heading (CONDITION_YAW) and hold it."""
        self._yaw_target = wrap_pi(yaw_ned_rad)

    def speed_override(self) -> SpeedOverride:
        """Return the speed overrides DO_CHANGE_SPEED changes in this mode."""
        return self.cursor.speed if self.mode is FlightMode.AUTO else self.guided_speed

    def approach_limits(self, speed: SpeedOverride) -> ApproachLimits:
        """Return the shaped approach's limits: parameters, overridden by DO_CHANGE_SPEED."""
        v = self.params.values
        return ApproachLimits(
            speed_xy_m_s=min(speed.xy_m_s or v["WP_SPEED"], v["SPD_MAX_XY"]),
            speed_up_m_s=min(speed.up_m_s or v["WP_SPEED_UP"], v["SPD_MAX_UP"]),
            speed_dn_m_s=min(speed.dn_m_s or v["WP_SPEED_DN"], v["SPD_MAX_DN"]),
            accel_m_s2=v["WP_ACCEL"],
            pos_xy_p=v["POS_XY_P"],
            pos_z_p=v["POS_Z_P"],
        )

    def nav_target(self) -> Vec3 | None:
        """Return the position the vehicle flies to now, if it flies to one."""
        mode = self.mode
        if mode is MODE_AUTO:
            return self.auto_target
        if mode is MODE_HOLD:
            return self._goto
        sp = self._sp
        if mode is MODE_GUIDED and isinstance(sp, PositionTarget):
            return sp.pos_enu_m
        return None

    def _rtl_destination(self) -> tuple[float, float]:
        """Return home, or the nearest rally point (home too when RALLY_INCL_HOME)."""
        home = (self.home_enu_m[0], self.home_enu_m[1])
        rally = [i.xy_enu_m for i in self.missions.items(MissionType.RALLY) if i.xy_enu_m]
        if not rally:
            return home
        if self.params.values["RALLY_INCL_HOME"]:
            rally.append(home)
        x, y = self.nav.pos_enu_m[0], self.nav.pos_enu_m[1]
        return min(rally, key=lambda p: math.hypot(p[0] - x, p[1] - y))

    def _fence(self) -> Fence | None:
        """Return the mission box together with the uploaded fence zones, if there are any."""
        if self._zones_version != self.missions.version:
            self._zones = zones_of(self.missions.items(MissionType.FENCE))
            self._zones_version = self.missions.version
        if not self._zones:
            return self.geofence
        return CombinedFence(self.geofence, self._zones)

    def _start_rtl(self) -> None:
        self._rtl_xy = self._rtl_destination()
        v = self.params.values
        z = max(self.home_enu_m[2] + v["RTL_ALT"], self.nav.pos_enu_m[2])
        if self.geofence is not None and v["FENCE_ENABLE"]:
            z = min(z, self.geofence.max_enu_m[2] - 1.0)
        self._rtl_z = z
        self._rtl_phase = RtlPhase.CLIMB
        self._z_target = self._rtl_z

    # ----- the control period ----------------------------------------------------------------
    def update(self, dt_s: float, nav: FdmSample, battery_pct: float) -> AttitudeCommand | None:
        """Run one control period; return the inner loops' setpoints, None when motors idle."""
        self.nav = nav
        if self.params.version != self._gains_version:
            self.gains = self._read_gains()
        self._detect_ground(dt_s)
        self._watch_sticks(dt_s)
        if not self.armed:
            return None
        for trig in self.failsafes.check(
            nav.sim_time_s,
            pos_enu_m=nav.pos_enu_m,
            battery_pct=battery_pct,
            airborne=not self.landed,
            fence=self._fence(),
            params=self.params,
        ):
            self._apply_failsafe(trig)
        self._auto_disarm(dt_s)
        if not self.armed:
            return None
        self._accel_ff = None
        if self.mode in STICK_MODES:
            return self._stick_command(dt_s)
        demand = self._mode_velocity(dt_s)
        if demand is None:
            self._vel_ctrl.reset()
            return None
        return self._fly_velocity(dt_s, *demand)

    def _fly_velocity(self, dt_s: float, vel_sp: Vec3, yaw_rate: float) -> AttitudeCommand:
        """Velocity loop (plus a position target's feed-forward) to roll, pitch and thrust."""
        nav = self.nav
        acc = self._vel_ctrl.update(dt_s, vel_sp, nav.vel_enu_m_s, self.gains)
        ff = self._accel_ff
        if ff is not None:  # only position targets carry one: the velocity path is unchanged
            acc = (acc[0] + ff[0], acc[1] + ff[1], acc[2] + ff[2])
        roll, pitch, thrust = accel_to_attitude(
            acc, self.yaw_ned_rad, self.mass_kg, self.gains.tilt_max_rad, self.thrust_max_n
        )
        return tuple.__new__(AttitudeCommand, (roll, pitch, yaw_rate, thrust))  # see VehicleState

    def _read_gains(self) -> Gains:
        v = self.params.values
        self._gains_version = self.params.version
        return Gains(
            vel_xy_p=v["VEL_XY_P"],
            vel_xy_i=v["VEL_XY_I"],
            vel_z_p=v["VEL_Z_P"],
            vel_z_i=v["VEL_Z_I"],
            acc_max_xy=v["ACC_MAX_XY"],
            acc_max_z=v["ACC_MAX_Z"],
            tilt_max_rad=math.radians(v["ANGLE_MAX"]),
            yaw_p=v["YAW_P"],
            yaw_rate_max_rad_s=math.radians(v["YAW_RATE_MAX"]),
        )

    def _detect_ground(self, dt_s: float) -> None:
        """Landed <-> airborne from height above ground and vertical speed."""
        agl, vz = self.nav.height_agl_m, self.nav.vel_enu_m_s[2]
        if self.landed:
            if agl > LIFTOFF_AGL_M:
                self.landed = False
                self._touch_s = 0.0
            return
        if agl < TOUCHDOWN_AGL_M and abs(vz) < TOUCHDOWN_VZ_M_S and self._descending():
            self._touch_s += dt_s
            if self._touch_s >= TOUCHDOWN_S:
                self.landed = True
                self._ground_s = 0.0
                self.emit(
                    Severity.INFO,
                    f"Landed at ({self.nav.pos_enu_m[0]:.1f}, {self.nav.pos_enu_m[1]:.1f}) m",
                )
        else:
            self._touch_s = 0.0

    def _descending(self) -> bool:
        """True when the mode is not asking to climb (touchdown may be declared)."""
        if not self.armed:
            return True
        if self.mode is FlightMode.TAKEOFF:
            return False
        if self.mode in STICK_MODES:
            return self.pilot_descending()
        if self.mode is FlightMode.RTL or (self.mode is FlightMode.AUTO and self.auto_rtl):
            return self._rtl_phase is RtlPhase.LAND
        return self._z_target <= self.nav.pos_enu_m[2] + 0.1 or self.mode is FlightMode.LAND

    def _auto_disarm(self, dt_s: float) -> None:
        if not self.landed or self.mode is FlightMode.TAKEOFF:
            self._ground_s = 0.0
            return
        self._ground_s += dt_s
        v = self.params.values
        if self.mode in (FlightMode.LAND, FlightMode.RTL) or self.auto_landed_out():
            if self._ground_s >= v["LAND_DISARM_S"]:
                self.set_armed(False, "landed")
        elif v["DISARM_DELAY"] > 0.0 and self._ground_s >= v["DISARM_DELAY"]:
            self.set_armed(False, "idle on the ground")

    def _apply_failsafe(self, trig: FailsafeTrigger) -> None:
        """Do what the trigger's parameter says; never climb out of a landing, never fall."""
        self.emit(trig.severity, f"{trig.text}: {trig.action.name}")
        if trig.action is FailsafeAction.NONE:
            return
        if self._goto is not None:  # a reposition target does not outrank a failsafe
            self._goto = None
            self._latch_targets()
        if self.landed:  # not yet lifted off counts too: the takeoff is abandoned
            if self.mode is FlightMode.TAKEOFF:
                self.enter_mode(self._after_takeoff, f"failsafe {trig.name}")
            self.set_armed(False, f"failsafe {trig.name} on the ground")
            return
        target = _ACTION_MODE[trig.action]
        if _MODE_RANK[target] > _MODE_RANK.get(self.mode, 0):
            self.enter_mode(target, f"failsafe {trig.name}")
        if trig.name == "fence" and self.geofence is not None and target is FlightMode.HOLD:
            self._z_target = min(self._z_target, self.geofence.max_enu_m[2] - 1.0)

    # ----- per-mode navigation ---------------------------------------------------------------
    def _mode_velocity(self, dt_s: float) -> tuple[Vec3, float] | None:
        """Return (velocity setpoint ENU, yaw rate NED) for the mode, None to idle on ground."""
        mode = self.mode
        if mode is MODE_AUTO:
            return self._auto_velocity(dt_s)  # takes off from the ground itself
        if self.landed and mode is not MODE_TAKEOFF:
            return None
        if mode is MODE_TAKEOFF:
            return self._takeoff_velocity()
        if mode is MODE_GUIDED:
            return self._guided_velocity(dt_s)
        if mode is MODE_HOLD and self._goto is not None:
            return self._fly_to(self._goto, dt_s, self.guided_speed)
        if mode is MODE_LAND:
            return self._land_velocity()
        if mode is MODE_RTL:
            return self._rtl_velocity()
        return self._hold_velocity(0.0, dt_s)  # HOLD

    def _yaw_rate(self) -> float:
        return yaw_rate_to_hold(self._yaw_target, self.yaw_ned_rad, self.gains)

    def _xy_towards(self, x: float, y: float, speed_max: float) -> tuple[float, float]:
        """Velocity towards (x, y) along the sqrt braking curve, at most speed_max."""
        v = self.params.values
        dx, dy = x - self.nav.pos_enu_m[0], y - self.nav.pos_enu_m[1]
        d = math.hypot(dx, dy)
        if d < 1e-6:
            return 0.0, 0.0
        s = sqrt_speed(d, speed_max, 0.5 * v["ACC_MAX_XY"], v["POS_XY_P"]) / d
        return dx * s, dy * s

    def _hold_xy_velocity(self) -> tuple[float, float]:
        """Brake until slow, then latch the point and hold it."""
        if self._hold_xy is None:
            vx, vy = self.nav.vel_enu_m_s[0], self.nav.vel_enu_m_s[1]
            if math.hypot(vx, vy) > BRAKED_SPEED_M_S:
                return 0.0, 0.0
            self._hold_xy = (self.nav.pos_enu_m[0], self.nav.pos_enu_m[1])
        return self._xy_towards(*self._hold_xy, self.params.values["SPD_MAX_XY"])

    def _z_velocity(self, vz_ff: float, dt_s: float) -> float:
        """Climb rate holding the altitude target, which moves with vz_ff on a leash."""
        v = self.params.values
        z = self.nav.pos_enu_m[2]
        if vz_ff != 0.0:  # a moving target stays on a leash so it cannot run away
            self._z_target = clip(self._z_target + vz_ff * dt_s, z - Z_LEASH_M, z + Z_LEASH_M)
        return clip(vz_ff + v["POS_Z_P"] * (self._z_target - z), -v["SPD_MAX_DN"], v["SPD_MAX_UP"])

    def _hold_velocity(self, vz_ff: float, dt_s: float) -> tuple[Vec3, float]:
        vx, vy = self._hold_xy_velocity()
        return (vx, vy, self._z_velocity(vz_ff, dt_s)), self._yaw_rate()

    def _takeoff_velocity(self) -> tuple[Vec3, float]:
        v = self.params.values
        z = self.nav.pos_enu_m[2]
        if z >= self._takeoff_z - 0.1:
            after = self._after_takeoff
            self.enter_mode(after, "takeoff complete")
            self._z_target = self._takeoff_z
            return self._hold_velocity(0.0, 0.0)
        vz = clip(v["POS_Z_P"] * (self._takeoff_z - z), 0.2, v["TKOFF_SPEED"])
        vx, vy = self._hold_xy_velocity()
        return (vx, vy, vz), self._yaw_rate()

    def _guided_velocity(self, dt_s: float) -> tuple[Vec3, float]:
        sp, v = self._sp, self.params.values
        if sp is None or self._guided_braking:
            return self._hold_velocity(0.0, dt_s)
        timeout = v["GUID_TIMEOUT"]
        holds_position = isinstance(sp, PositionTarget) and sp.pos_enu_m is not None
        if (
            timeout > 0.0
            and self.nav.sim_time_s - self.last_sp_s > timeout
            and not holds_position  # ArduCopter: position targets are held, velocities time out
        ):
            self._guided_braking = True
            self._latch_targets()
            self.emit(Severity.WARNING, f"Guided: no setpoint for {timeout:.1f} s, braking")
            return self._hold_velocity(0.0, dt_s)
        if isinstance(sp, PositionTarget):
            return self._target_velocity(sp, dt_s)
        ve, vn, vu = sp.vel_enu_m_s
        lim = v["SPD_MAX_XY"]
        n = math.hypot(ve, vn)
        if n > lim:
            ve, vn = ve * lim / n, vn * lim / n
        vz = self._z_velocity(clip(vu, -v["SPD_MAX_DN"], v["SPD_MAX_UP"]), dt_s)
        if sp.yaw_rate_rad_s is not None and sp.yaw_enu_rad is None:
            self._yaw_target = self.yaw_ned_rad
            lim_r = self.gains.yaw_rate_max_rad_s
            return (ve, vn, vz), clip(-sp.yaw_rate_rad_s, -lim_r, lim_r)
        return (ve, vn, vz), self._yaw_rate()

    def _fly_to(
        self, target_enu_m: Vec3, dt_s: float, speed: SpeedOverride, track_from: Vec3 | None = None
    ) -> tuple[Vec3, float]:
        """Shaped approach to a position (and hold there), heading held."""
        self._z_target = target_enu_m[2]
        limits = self.approach_limits(speed)
        pos = self.nav.pos_enu_m
        vel = self._pos_ctrl.velocity(dt_s, pos, target_enu_m, limits, track_from_enu_m=track_from)
        self._accel_ff = self._pos_ctrl.accel_ff_enu_m_s2
        return vel, self._yaw_rate()

    def _target_velocity(self, sp: PositionTarget, dt_s: float) -> tuple[Vec3, float]:
        """GUIDED position / velocity / acceleration target (SET_POSITION_TARGET_*)."""
        v = self.params.values
        self._accel_ff = sp.accel_enu_m_s2
        if sp.pos_enu_m is not None:
            self._z_target = sp.pos_enu_m[2]
            vel = self._pos_ctrl.velocity(
                dt_s,
                self.nav.pos_enu_m,
                sp.pos_enu_m,
                self.approach_limits(self.guided_speed),
                vel_ff_enu_m_s=sp.vel_enu_m_s or (0.0, 0.0, 0.0),
            )
            shaped = self._pos_ctrl.accel_ff_enu_m_s2
            ff = sp.accel_enu_m_s2 or (0.0, 0.0, 0.0)
            self._accel_ff = (shaped[0] + ff[0], shaped[1] + ff[1], shaped[2] + ff[2])
        else:
            if sp.vel_enu_m_s is not None:
                ve, vn, vu = sp.vel_enu_m_s
            else:  # acceleration only: the velocity target integrates it
                base = self._accel_vel or self.nav.vel_enu_m_s
                acc = sp.accel_enu_m_s2 or (0.0, 0.0, 0.0)
                ve, vn, vu = (base[i] + acc[i] * dt_s for i in range(3))
                self._accel_vel = (ve, vn, vu)
            ve, vn = limit_norm2(ve, vn, v["SPD_MAX_XY"])
            vel = (ve, vn, self._z_velocity(clip(vu, -v["SPD_MAX_DN"], v["SPD_MAX_UP"]), dt_s))
        if sp.yaw_rate_rad_s is not None and sp.yaw_enu_rad is None:
            self._yaw_target = self.yaw_ned_rad
            lim_r = self.gains.yaw_rate_max_rad_s
            return vel, clip(-sp.yaw_rate_rad_s, -lim_r, lim_r)
        return vel, self._yaw_rate()

    def _descent_speed(self) -> float:
        v = self.params.values
        return v["LAND_SPEED_HI"] if self.nav.height_agl_m > v["LAND_ALT_LOW"] else v["LAND_SPEED"]

    def _land_velocity(self) -> tuple[Vec3, float]:
        vx, vy = self._hold_xy_velocity()
        self._z_target = self.nav.pos_enu_m[2]
        return (vx, vy, -self._descent_speed()), self._yaw_rate()

    def _rtl_velocity(self) -> tuple[Vec3, float]:
        v = self.params.values
        pos = self.nav.pos_enu_m
        hx, hy = self._rtl_xy
        if self._rtl_phase is RtlPhase.CLIMB:
            if pos[2] >= self._rtl_z - 0.5:
                self._rtl_phase = RtlPhase.RETURN
                self.emit(Severity.INFO, "RTL: returning home")
            return self._hold_velocity(0.0, 0.0)
        if self._rtl_phase is RtlPhase.RETURN:
            if math.hypot(hx - pos[0], hy - pos[1]) < ARRIVED_M:
                self._rtl_phase = RtlPhase.LAND
                self._hold_xy = (hx, hy)
                self.emit(Severity.INFO, "RTL: landing")
            vx, vy = self._xy_towards(hx, hy, v["RTL_SPEED"])
            return (vx, vy, self._z_velocity(0.0, 0.0)), self._yaw_rate()
        self._hold_xy = (hx, hy)
        return self._land_velocity()
