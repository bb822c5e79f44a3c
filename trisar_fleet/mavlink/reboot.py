"""MAV_CMD_PREFLIGHT_REBOOT_SHUTDOWN answered as ArduPilot does, then the autopilot power-cycles.

ArduPilot refuses a reboot while armed (FAILED) unless param 6 carries its force magic
20190226, then takes only param 1 = 1 (reboot) or 3 (reboot into the bootloader, which SITL boots
through) and answers the rest UNSUPPORTED; PX4 denies it while armed and has no force. An accepted
reboot is acknowledged first; at the endpoint's next pass the autopilot goes silent for
`REBOOT_SILENT_S` (nothing sent, nothing heard, as a flight controller's boot), then boots:
disarmed, in its boot mode, on the ground where it is (home set there), its sensors settling
again, time_boot_ms counting from the power cycle. Parameters, missions and the
signing key stay, as in ArduPilot's storage (docs/vehicle-mavlink.md#reboot).
"""

from __future__ import annotations

import enum
import math

from trisar_fleet.contract.personality import Personality
from trisar_fleet.mavlink.commands import ACCEPTED, DENIED, FAILED, UNSUPPORTED, Reply
from trisar_fleet.vehicle.types import VehicleState

REBOOT_FORCE_MAGIC = 20190226  # ArduPilot: param 6 forces a reboot while armed
REBOOT_SILENT_S = 3.0  # a flight controller's boot: bootloader wait, then sensors starting
_REBOOT_ACTIONS = frozenset({1, 3})  # reboot, reboot into the bootloader


class Phase(enum.Enum):
    """Where the autopilot is in a power cycle, as one endpoint pass sees it."""

    RUNNING = "running"
    POWER_OFF = "power_off"  # this pass: the reboot starts, the link falls silent
    SILENT = "silent"
    BOOTED = "booted"  # this pass: the autopilot is up again


# Every pass's answer, bound once: on Python 3.11 a member read off its Enum class goes through
# EnumType's __getattr__ hook, as dear as a call (the endpoint tests it every pass too).
RUNNING = Phase.RUNNING


def reboot_reply(personality: Personality, params: tuple[float, ...], armed: bool) -> Reply:
    """Return the answer to a reboot command (ACCEPTED: reboot after this ACK)."""
    action = int(params[0]) if math.isfinite(params[0]) else -1
    if personality is Personality.PX4:
        if action == 0:
            return Reply(ACCEPTED)  # PX4: "do nothing" for the autopilot
        if armed:
            return Reply(DENIED, "Reboot: disarm first")
    elif armed and not (math.isfinite(params[5]) and int(params[5]) == REBOOT_FORCE_MAGIC):
        return Reply(FAILED, f"Reboot: disarm first (or force with param6 {REBOOT_FORCE_MAGIC})")
    if action not in _REBOOT_ACTIONS:
        return Reply(UNSUPPORTED, f"Reboot: param1 {params[0]:g} is not 1 (reboot) or 3")
    return Reply(ACCEPTED)


class RebootCycle:
    """The power-cycle clock of one vehicle: silent for REBOOT_SILENT_S, then booted.

    The silence ends by sim time, so it is the same at any speed-up and in lockstep; only when
    sim time has stood still for as long (a paused lockstep clock) does the wall clock end it,
    so a paused vehicle does not stay silent for ever.
    """

    def __init__(self, silent_s: float = REBOOT_SILENT_S) -> None:
        self.silent_s = silent_s
        self.boot_s = 0.0  # sim time of the last power cycle; time_boot_ms counts from it
        self._pending = False
        self._until: float | None = None  # sim time the silence ends at
        self._last_sim_s = 0.0
        self._sim_moved_wall_s = 0.0  # wall time sim time last advanced at
        self.reboots = 0

    @property
    def silent(self) -> bool:
        """Return True while the autopilot is booting (nothing in or out)."""
        return self._until is not None

    def request(self) -> None:
        """Reboot at the next pass (after the ACK went out)."""
        self._pending = True

    def step(self, sim_s: float, wall_s: float) -> Phase:
        """Advance the cycle to now and say what this pass is."""
        if sim_s != self._last_sim_s:
            self._last_sim_s, self._sim_moved_wall_s = sim_s, wall_s
        if self._pending:
            self._pending = False
            self._until = sim_s + self.silent_s
            self._sim_moved_wall_s = wall_s
            self.boot_s = sim_s
            return Phase.POWER_OFF
        if self._until is None:
            return RUNNING
        stood_still = wall_s - self._sim_moved_wall_s >= self.silent_s
        if sim_s < self._until and not stood_still:
            return Phase.SILENT
        self._until = None
        self.reboots += 1
        return Phase.BOOTED

    def since_boot(self, state: VehicleState) -> VehicleState:
        """Return the state as the rebooted autopilot reports it (its clock from the cycle)."""
        if self.boot_s == 0.0:
            return state
        return state._replace(sim_time_s=state.sim_time_s - self.boot_s)

    def reset(self) -> None:
        """Forget any cycle (a sim reset starts the clock, and the autopilot, over)."""
        self.boot_s = 0.0
        self._pending = False
        self._until = None
