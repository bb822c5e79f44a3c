"""AUTO flight: how the autopilot flies each navigation item of the stored mission.

Mixed into `autopilot.Autopilot` (it uses the autopilot's own flight pieces: the shaped approach,
LAND and RTL); the cursor (`auto.MissionCursor`) says which item flies. Semantics, as ArduCopter
and PX4 document them: NAV_WAYPOINT flies the leg from the last waypoint with track keeping,
arrives within param2 (or WP_RADIUS), holds param1 seconds, turns to param4 when finite;
NAV_TAKEOFF climbs to its altitude where it is (done at once when already higher); starting AUTO
on the ground with any other first item climbs to TKOFF_ALT first (PX4's mission takeoff);
NAV_LOITER_TIME / _UNLIM hold at their point; NAV_LAND flies over its point (lat/lon 0: here)
and lands; NAV_RETURN_TO_LAUNCH flies the RTL (rally points included). At the mission's end the
vehicle holds where it is: in AUTO for ArduCopter (its "mission complete" loiter), in HOLD
(AUTO.LOITER) for PX4 (`end_in_hold`); on the ground it disarms.
"""

from __future__ import annotations

import math
from typing import TYPE_CHECKING

from trisar_fleet.contract.frames import wrap_pi
from trisar_fleet.contract.personality import FlightMode
from trisar_fleet.vehicle.auto import MissionCursor, MissionState
from trisar_fleet.vehicle.mission import Cmd, MissionItem, MissionStore, MissionType
from trisar_fleet.vehicle.position import PositionController
from trisar_fleet.vehicle.types import Severity, Vec3

if TYPE_CHECKING:
    from trisar_fleet.vehicle.autopilot import Autopilot

CLIMB_DONE_M = 0.5
LAND_OVER_M = 1.0
_LANDING = frozenset({Cmd.NAV_LAND, Cmd.NAV_RETURN_TO_LAUNCH})


class AutoFlight:
    """The AUTO part of the autopilot; `self` is always the Autopilot."""

    def _init_auto(self) -> None:
        self._pos_ctrl = PositionController()
        self.missions = MissionStore()
        self.cursor = MissionCursor()
        self.end_in_hold = False

    def _boot_auto(self: Autopilot) -> None:
        """Forget the stored items and the progress (a reboot or sim reset)."""
        self.missions.clear()
        self.cursor.load(())
        self.auto_target: Vec3 | None = None
        self.auto_leg_from: Vec3 | None = None
        self.auto_rtl = False
        self._auto_climb_z: float | None = None
        self._auto_last_wp: Vec3 | None = None
        self._auto_descending = False

    def load_mission(self: Autopilot) -> None:
        """Take the stored mission as the plan to fly (after an upload or clear)."""
        self.cursor.load(self.missions.items(MissionType.MISSION))

    def auto_landed_out(self: Autopilot) -> bool:
        """Return whether AUTO is on the ground after a landing item or the mission's end."""
        if self.mode is not FlightMode.AUTO:
            return False
        item = self.cursor.resolve()
        return item is None or item.command in _LANDING

    def _enter_auto(self: Autopilot) -> None:
        cur = self.cursor
        if cur.state is MissionState.COMPLETE:
            cur.restart()
        cur.state = MissionState.ACTIVE
        cur.item_started = False
        self._auto_last_wp = None  # a resumed leg starts where the vehicle is
        self._auto_climb_z = None

    def _auto_velocity(self: Autopilot, dt_s: float) -> tuple[Vec3, float] | None:
        cur = self.cursor
        was = cur.state
        item = cur.resolve()
        if item is None:
            return self._mission_end(dt_s, was is not MissionState.COMPLETE)
        if not cur.item_started:
            self._start_item(item)
        if item.command in _LANDING:
            if self.landed:
                cur.complete()
                return None
            if item.command == Cmd.NAV_RETURN_TO_LAUNCH:
                return self._rtl_velocity()
            return self._auto_land(dt_s)
        takeoff = item.command == Cmd.NAV_TAKEOFF
        if self.landed and self._auto_climb_z is None and self.armed and not takeoff:
            climb = self.params.values["TKOFF_ALT"]
            self._auto_climb_z = self.home_enu_m[2] + climb
            self.emit(Severity.INFO, f"Mission: taking off to {climb:.1f} m")
        if self._auto_climb_z is not None:
            return self._auto_climb(dt_s)
        if takeoff:
            return self._auto_takeoff(dt_s)
        return self._auto_fly(item, dt_s)

    def _item_target(self: Autopilot, item: MissionItem) -> Vec3:
        """Return where an item flies to; lat/lon 0 mean here, altitude 0 (relative) this one."""
        here = self.nav.pos_enu_m
        x, y = item.xy_enu_m if item.xy_enu_m is not None else (here[0], here[1])
        if item.alt_above_home:
            z = here[2] if item.alt_m == 0.0 else self.home_enu_m[2] + item.alt_m
        else:
            z = item.alt_m
        return x, y, z

    def _start_item(self: Autopilot, item: MissionItem) -> None:
        cur = self.cursor
        cur.item_started = True
        self.auto_rtl = item.command == Cmd.NAV_RETURN_TO_LAUNCH
        self._auto_descending = False
        here = self.nav.pos_enu_m
        self.auto_leg_from = self._auto_last_wp or here
        if item.command == Cmd.NAV_TAKEOFF:
            z = self._item_target(item)[2]
            self.auto_target = (here[0], here[1], max(z, here[2]))
        elif item.command == Cmd.NAV_LAND:
            x, y, _ = self._item_target(item)
            self.auto_target = (x, y, here[2])
        elif self.auto_rtl:
            self._start_rtl()
            self.auto_target = None
        else:
            self.auto_target = self._item_target(item)
        yaw_deg = item.params[3]
        if item.command != Cmd.NAV_RETURN_TO_LAUNCH and math.isfinite(yaw_deg):
            self._yaw_target = wrap_pi(math.radians(yaw_deg))
        self._pos_ctrl.reset(self.nav.vel_enu_m_s)
        self.emit(Severity.INFO, f"Mission: {item.seq} {Cmd(item.command).name}")

    def _mission_end(self: Autopilot, dt_s: float, just_ended: bool) -> tuple[Vec3, float] | None:
        if just_ended:
            self.emit(Severity.INFO, "Mission complete")
            self.auto_target = None
            self._latch_targets()
            if self.end_in_hold and not self.landed:
                self.enter_mode(FlightMode.HOLD, "mission complete")
                return self._hold_velocity(0.0, dt_s)
        if self.landed:
            return None
        return self._hold_velocity(0.0, dt_s)

    def _auto_climb(self: Autopilot, dt_s: float) -> tuple[Vec3, float]:
        """Take off straight up to _auto_climb_z before the first item (mission takeoff)."""
        assert self._auto_climb_z is not None
        here = self.nav.pos_enu_m
        start = self.auto_leg_from or here
        target = (start[0], start[1], self._auto_climb_z)
        if here[2] >= self._auto_climb_z - CLIMB_DONE_M:
            self._auto_climb_z = None
            self._auto_last_wp = here
            self.cursor.item_started = False  # the first leg starts up here
        return self._fly_to(target, dt_s, self.cursor.speed)

    def _auto_takeoff(self: Autopilot, dt_s: float) -> tuple[Vec3, float]:
        target = self.auto_target
        assert target is not None
        if self.nav.pos_enu_m[2] >= target[2] - CLIMB_DONE_M:
            self._auto_last_wp = self.nav.pos_enu_m
            self.cursor.complete()
        return self._fly_to(target, dt_s, self.cursor.speed)

    def _auto_fly(self: Autopilot, item: MissionItem, dt_s: float) -> tuple[Vec3, float]:
        """Waypoint and loiter items: fly the leg, arrive, hold for their time."""
        cur, target = self.cursor, self.auto_target
        assert target is not None
        p1, p2 = item.params[0], item.params[1]
        radius = p2 if item.command == Cmd.NAV_WAYPOINT and p2 > 0.0 else None
        radius = radius or self.params.values["WP_RADIUS"]
        now = self.nav.sim_time_s
        if cur.arrived_s is None and math.dist(self.nav.pos_enu_m, target) <= radius:
            cur.arrived_s = now
        if cur.arrived_s is not None and item.command != Cmd.NAV_LOITER_UNLIM:
            hold = p1 if math.isfinite(p1) else 0.0
            if now - cur.arrived_s >= hold - 1e-9:
                self._auto_last_wp = target
                cur.complete()
        track = None if cur.arrived_s is not None else self.auto_leg_from
        return self._fly_to(target, dt_s, cur.speed, track)

    def _auto_land(self: Autopilot, dt_s: float) -> tuple[Vec3, float]:
        """Fly over the landing point at the current height, then descend as LAND does."""
        target = self.auto_target
        assert target is not None
        here = self.nav.pos_enu_m
        if not self._auto_descending:
            if math.hypot(target[0] - here[0], target[1] - here[1]) > LAND_OVER_M:
                return self._fly_to(target, dt_s, self.cursor.speed, self.auto_leg_from)
            self._auto_descending = True
            self._hold_xy = (target[0], target[1])
        return self._land_velocity()
