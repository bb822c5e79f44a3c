"""The take-off phase of a MAVLink fleet, one control step at a time, as each stack wants it.

ArduCopter: GUIDED -> arm -> NAV_TAKEOFF (p7 = altitude above home) -> climb -> velocity hold.
PX4: arm -> MIS_TAKEOFF_ALT -> NAV_TAKEOFF (p7 NaN) -> climb -> stream zero setpoints for more
than a second -> OFFBOARD -> velocity hold. Both then steer to the exact start point with a
bounded proportional velocity until every vehicle is within tolerance and still: the paper's
initial condition, from which the measured episode starts.

Driven tick by tick by the MAVLink fleet (lockstep needs ticks for anything to happen on the
vehicle); each call to `act` takes at most one command, and commands wait for their ACK before
the tick, so the phase is as deterministic as the rest. Arming waits for the PREARM bit of
SYS_STATUS where the vehicle reports it.
"""

from __future__ import annotations

import enum
import logging
import math
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from trisar_fleet.contract.personality import FlightMode, Personality
from trisar_fleet.contract.telemetry import VehicleTelemetry
from trisar_gcs.errors import CommandRejected
from trisar_gcs.links.mavlink_link import (
    PX4_TAKEOFF_ALT_PARAM,
    CommandSpec,
    MavlinkLink,
    arm_command,
    mode_command,
    takeoff_command,
)

logger = logging.getLogger(__name__)

CLIMB_DONE_MARGIN_M = 0.6
OFFBOARD_PRESTREAM_S = 1.2
HOLD_GAIN_PER_S = 1.0
HOLD_SPEED_MAX_M_S = 3.0
START_TOLERANCE_M = 0.5
START_STILL_M_S = 0.3
COMMAND_TIMEOUT_S = 3.0
MAX_TEMPORARY_REFUSALS = 60
RETRY_AFTER_S = 0.5
READY_WAIT_S = 10.0


class Phase(enum.Enum):
    """Where one vehicle is on its way to the start point."""

    WAIT_READY = "wait_ready"
    SET_GUIDED = "set_guided"
    ARM = "arm"
    TAKEOFF = "takeoff"
    CLIMB = "climb"
    PRESTREAM = "prestream"
    OFFBOARD = "offboard"
    STEER = "steer"
    AT_START = "at_start"


@dataclass(slots=True)
class VehicleBringup:
    """The take-off state of one vehicle; `act` returns the velocity to stream, if any."""

    link: MavlinkLink
    start_enu_m: np.ndarray
    phase: Phase = Phase.WAIT_READY
    since_s: float = 0.0
    refusals: int = 0
    retry_at_s: float = -math.inf
    home_z_m: float = math.nan

    @property
    def personality(self) -> Personality:
        """The vehicle's flight stack, from its heartbeat."""
        return self.link.personality

    def _go(self, phase: Phase, now_s: float) -> None:
        logger.info(
            "vehicle %s: take-off phase %s at %.1f s", self.link.system_id, phase.value, now_s
        )
        self.phase = phase
        self.since_s = now_s

    def _once(self, spec: CommandSpec) -> Callable[[], None]:
        """Return a call sending spec and waiting for its ACK, not retrying a "not now"."""
        return lambda: self.link.command(spec, COMMAND_TIMEOUT_S, retry_temporary=False)

    def _command(self, next_phase: Phase, run: Callable[[], None], now_s: float) -> None:
        """Run one command; go to next_phase once accepted, retry a temporary refusal later."""
        if now_s < self.retry_at_s:
            return
        try:
            run()
        except CommandRejected as exc:
            if exc.result != "TEMPORARILY_REJECTED" or self.refusals >= MAX_TEMPORARY_REFUSALS:
                raise
            self.refusals += 1
            self.retry_at_s = now_s + RETRY_AFTER_S
            logger.debug(
                "vehicle %s: %s refused for now: %s", self.link.system_id, exc.command, exc.reason
            )
            return
        self._go(next_phase, now_s)

    def act(self, state: VehicleTelemetry, now_s: float) -> tuple[float, float, float] | None:
        """Take this step's action; return the velocity to send (ENU m/s), or None for none."""
        link = self.link
        px4 = self.personality is Personality.PX4
        if self.phase is Phase.WAIT_READY:
            self.home_z_m = state.pos_enu_m[2]
            # Arm once SYS_STATUS says ready; a vehicle that never says so is tried anyway.
            if link.prearm_ok or now_s - self.since_s >= READY_WAIT_S:
                self._go(Phase.ARM if px4 else Phase.SET_GUIDED, now_s)
            return None
        if self.phase is Phase.SET_GUIDED:
            spec = mode_command(self.personality, FlightMode.GUIDED)
            self._command(Phase.ARM, self._once(spec), now_s)
            return None
        if self.phase is Phase.ARM:
            self._command(Phase.TAKEOFF, self._once(arm_command()), now_s)
            return None
        if self.phase is Phase.TAKEOFF:
            self._takeoff(now_s)
            return None
        if self.phase is Phase.CLIMB:
            if state.pos_enu_m[2] >= float(self.start_enu_m[2]) - CLIMB_DONE_MARGIN_M:
                self._go(Phase.PRESTREAM if px4 else Phase.STEER, now_s)
            return None
        if self.phase is Phase.PRESTREAM:
            if now_s - self.since_s >= OFFBOARD_PRESTREAM_S:
                self._go(Phase.OFFBOARD, now_s)
            return (0.0, 0.0, 0.0)
        if self.phase is Phase.OFFBOARD:
            spec = mode_command(self.personality, FlightMode.GUIDED)
            self._command(Phase.STEER, self._once(spec), now_s)
            return (0.0, 0.0, 0.0)
        return self._steer(state, now_s)

    def _takeoff(self, now_s: float) -> None:
        link = self.link
        alt_m = float(self.start_enu_m[2]) - self.home_z_m  # NAV_TAKEOFF: above home

        def run() -> None:
            if self.personality is Personality.PX4:
                link.set_param(PX4_TAKEOFF_ALT_PARAM, alt_m)
            self._once(takeoff_command(self.personality, alt_m))()

        self._command(Phase.CLIMB, run, now_s)

    def _steer(self, state: VehicleTelemetry, now_s: float) -> tuple[float, float, float]:
        error = self.start_enu_m - np.asarray(state.pos_enu_m)
        dist = float(np.linalg.norm(error))
        speed = math.dist(state.vel_enu_m_s, (0.0, 0.0, 0.0))
        at = dist <= START_TOLERANCE_M and speed <= START_STILL_M_S
        if at and self.phase is Phase.STEER:
            self._go(Phase.AT_START, now_s)
        elif not at and self.phase is Phase.AT_START:
            self._go(Phase.STEER, now_s)
        vel = error * HOLD_GAIN_PER_S
        norm = float(np.linalg.norm(vel))
        if norm > HOLD_SPEED_MAX_M_S:
            vel *= HOLD_SPEED_MAX_M_S / norm
        return (float(vel[0]), float(vel[1]), float(vel[2]))
