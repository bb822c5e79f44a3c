"""The AUTO mission cursor: which item flies now, DO items applied on the way, what was reached.

Pure and sim-timed. The autopilot flies the navigation item `resolve()` returns and calls
`complete()` when it is done; DO_JUMP and DO_CHANGE_SPEED are applied here as the cursor passes
them. Every item passed or completed is queued in `reached` (MISSION_ITEM_REACHED), which is how
MAVSDK's mission progress and DroneKit's `commands.next` follow a mission. The cursor survives a
mode change (AUTO resumes at the current item, as ArduCopter does) and starts over once the
mission was completed.
"""

from __future__ import annotations

import enum
import math
from dataclasses import dataclass, field

from trisar_fleet.vehicle.mission import NAV_COMMANDS, Cmd, MissionItem

SPEED_AIR = 0
SPEED_GROUND = 1
SPEED_CLIMB = 2
SPEED_DESCENT = 3


class MissionState(enum.IntEnum):
    """MISSION_STATE (MISSION_CURRENT.mission_state)."""

    NO_MISSION = 1
    NOT_STARTED = 2
    ACTIVE = 3
    PAUSED = 4
    COMPLETE = 5


@dataclass(slots=True)
class SpeedOverride:
    """Speeds a DO_CHANGE_SPEED set (None: the parameter's value)."""

    xy_m_s: float | None = None
    up_m_s: float | None = None
    dn_m_s: float | None = None

    def apply(self, speed_type: float, speed_m_s: float) -> None:
        """Apply DO_CHANGE_SPEED (param1 type, param2 speed; -1 or -2 mean no change / default)."""
        if not math.isfinite(speed_m_s) or speed_m_s == -1.0:
            return
        value = None if speed_m_s <= 0.0 else speed_m_s
        kind = int(speed_type) if math.isfinite(speed_type) else SPEED_GROUND
        if kind == SPEED_CLIMB:
            self.up_m_s = value
        elif kind == SPEED_DESCENT:
            self.dn_m_s = value
        else:
            self.xy_m_s = value


@dataclass(slots=True)
class MissionCursor:
    """Progress through one stored mission; `first_seq` is 1 where seq 0 is home (ArduCopter)."""

    items: tuple[MissionItem, ...] = ()
    first_seq: int = 0
    current: int = 0
    state: MissionState = MissionState.NO_MISSION
    speed: SpeedOverride = field(default_factory=SpeedOverride)
    reached: list[int] = field(default_factory=list)
    jumps_done: dict[int, int] = field(default_factory=dict)
    item_started: bool = False  # the autopilot set up the current nav item
    arrived_s: float | None = None  # when the current nav item's position was reached

    def load(self, items: tuple[MissionItem, ...]) -> None:
        """Take a new plan; progress starts over."""
        self.items = items
        self.restart()

    def restart(self) -> None:
        """Go back to the first item, forget jump counts and speed changes."""
        self.current = self.first_seq
        self.state = MissionState.NOT_STARTED if self.has_nav() else MissionState.NO_MISSION
        self.speed = SpeedOverride()
        self.jumps_done.clear()
        self._new_item()

    def has_nav(self) -> bool:
        """Return whether the plan has any navigation item to fly."""
        return any(i.command in NAV_COMMANDS for i in self.items[self.first_seq :])

    def set_current(self, seq: int) -> bool:
        """Jump to item seq (MISSION_SET_CURRENT); False when there is no such item."""
        if not self.first_seq <= seq < len(self.items):
            return False
        self.current = seq
        if self.state is MissionState.COMPLETE:
            self.state = MissionState.PAUSED
        self._new_item()
        return True

    def _new_item(self) -> None:
        self.item_started = False
        self.arrived_s = None

    def resolve(self) -> MissionItem | None:
        """Return the navigation item to fly, applying DO items before it; None at the end."""
        if self.state is MissionState.COMPLETE:
            return None
        for _ in range(4 * len(self.items) + 4):  # a DO_JUMP loop without NAV items ends here
            if self.current >= len(self.items):
                self.state = MissionState.COMPLETE
                return None
            item = self.items[self.current]
            if item.command in NAV_COMMANDS:
                return item
            self._do(item)
        self.state = MissionState.COMPLETE
        return None

    def _do(self, item: MissionItem) -> None:
        """Apply one DO item and move past it."""
        p1, p2 = item.params[0], item.params[1]
        if item.command == Cmd.DO_JUMP:
            done = self.jumps_done.get(item.seq, 0)
            if p2 < 0 or done < p2:
                self.jumps_done[item.seq] = done + 1
                self.reached.append(item.seq)
                self.current = max(int(p1), self.first_seq)
                self._new_item()
                return
        elif item.command == Cmd.DO_CHANGE_SPEED:
            self.speed.apply(p1, p2)
        self.reached.append(item.seq)
        self.current += 1
        self._new_item()

    def complete(self) -> None:
        """The current navigation item is done: report it reached and move on."""
        self.reached.append(self.current)
        self.current += 1
        self._new_item()

    def drain_reached(self) -> list[int]:
        """Return and forget the items reached since the last call."""
        out, self.reached = self.reached, []
        return out
