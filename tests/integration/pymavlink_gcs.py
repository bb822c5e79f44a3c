"""A minimal pymavlink ground station for tests: the way ArduPilot's docs drive a copter.

Listens `udpin` on the drone's GCS port, heartbeats at 1 Hz while waiting, remembers the last
message of each type, and waits with bounded polling only.
"""

from __future__ import annotations

import time
from collections.abc import Callable
from typing import Any

from pymavlink import mavutil
from pymavlink.dialects.v20 import ardupilotmega as mavlink2

Message = Any


class PymavlinkGcs:
    """One udpin link to one vehicle."""

    def __init__(self, host: str, port: int) -> None:
        self.conn = mavutil.mavlink_connection(
            f"udpin:{host}:{port}", source_system=255, source_component=190, dialect="ardupilotmega"
        )
        self.last: dict[str, Message] = {}
        self.seen: list[Message] = []
        self._next_beat = 0.0

    @property
    def mav(self) -> Any:
        """Return the pymavlink MAVLink object (its *_send methods)."""
        return self.conn.mav

    def pump(self, timeout_s: float = 0.05) -> None:
        """Heartbeat when due; read what arrives within timeout_s."""
        now = time.monotonic()
        if now >= self._next_beat:
            self.mav.heartbeat_send(mavlink2.MAV_TYPE_GCS, mavlink2.MAV_AUTOPILOT_INVALID, 0, 0, 0)
            self._next_beat = now + 1.0
        msg = self.conn.recv_match(blocking=True, timeout=timeout_s)
        while msg is not None:
            self.last[msg.get_type()] = msg
            self.seen.append(msg)
            msg = self.conn.recv_match(blocking=False)

    def wait(self, what: str, pred: Callable[[], bool], timeout_s: float) -> None:
        """Pump until pred() holds; raise TimeoutError naming `what`."""
        deadline = time.monotonic() + timeout_s
        while not pred():
            if time.monotonic() > deadline:
                raise TimeoutError(f"pymavlink GCS: {what} not within {timeout_s} s")
            self.pump()

    def wait_msg(
        self,
        mtype: str,
        pred: Callable[[Message], bool],
        timeout_s: float,
        since: int | None = None,
    ) -> Message:
        """Wait for a message of a type that satisfies pred, new since index `since` (or now)."""
        start = len(self.seen) if since is None else since
        found: list[Message] = []

        def check() -> bool:
            for m in self.seen[start:]:
                if m.get_type() == mtype and pred(m):
                    found.append(m)
                    return True
            return False

        self.wait(f"{mtype} matching", check, timeout_s)
        return found[0]

    def connect(self, timeout_s: float = 15.0) -> Message:
        """Wait for the vehicle's heartbeat and adopt its system id as target."""
        hb = self.wait_msg("HEARTBEAT", lambda m: m.get_srcSystem() != 255, timeout_s)
        self.conn.target_system = hb.get_srcSystem()
        self.conn.target_component = hb.get_srcComponent()
        return hb

    def command(self, command: int, *params: float, timeout_s: float = 5.0) -> Message:
        """Send COMMAND_LONG and return its COMMAND_ACK."""
        p = [*params, *([0.0] * (7 - len(params)))]
        self.mav.command_long_send(
            self.conn.target_system, self.conn.target_component, command, 0, *p
        )
        return self.wait_msg("COMMAND_ACK", lambda m: m.command == command, timeout_s)

    def mode(self) -> str:
        """Return the flight mode name pymavlink gives the last heartbeat."""
        return mavutil.mode_string_v10(self.last["HEARTBEAT"])

    def armed(self) -> bool:
        """Return the armed flag of the last heartbeat."""
        return bool(self.last["HEARTBEAT"].base_mode & mavlink2.MAV_MODE_FLAG_SAFETY_ARMED)

    def rel_alt_m(self) -> float:
        """Return the altitude above home from the last GLOBAL_POSITION_INT."""
        return self.last["GLOBAL_POSITION_INT"].relative_alt / 1000.0

    def close(self) -> None:
        """Close the socket."""
        self.conn.close()
