"""The endpoint's impaired radio: both directions of impairment.py on the drone's clock.

A thin adapter between the endpoint's socket and its handlers: datagrams read from the socket
enter the uplink pipe and are handled when it releases them, datagrams to send enter the
downlink pipe and reach the socket when it releases them. The clock is the drone's: wall
seconds in realtime, sim seconds in lockstep (so a lockstep episode's delays are sim time and
reproducible). Each datagram's random draws come from its first frame's message id's stream.
In lockstep `pause_clock` is the wall clock: what is not a setpoint also arrives once its delay
has passed there, so links work while sim time stands still (impairment.py).
"""

from __future__ import annotations

from collections.abc import Callable

from trisar_fleet.contract.link_impairment import LinkImpairment
from trisar_fleet.mavlink.impairment import ImpairedPipe

SETPOINT_IDS = frozenset({84, 86})  # SET_POSITION_TARGET_LOCAL_NED, SET_POSITION_TARGET_GLOBAL_INT


def first_frame(data: bytes) -> tuple[int, int] | None:
    """Return (message id, header seq) of a datagram's first MAVLink frame, or None."""
    if len(data) >= 10 and data[0] == 0xFD:
        return data[7] | (data[8] << 8) | (data[9] << 16), data[4]
    if len(data) >= 6 and data[0] == 0xFE:
        return data[5], data[2]
    return None


class Radio:
    """Uplink (ground to vehicle) and downlink (vehicle to ground) pipes on one clock."""

    def __init__(
        self,
        uplink: LinkImpairment,
        downlink: LinkImpairment,
        seed: int,
        clock: Callable[[], float],
        pause_clock: Callable[[], float] | None = None,
    ) -> None:
        self.up = ImpairedPipe(uplink, seed, "up")
        self.down = ImpairedPipe(downlink, seed, "down")
        self._clock = clock
        self._pause_clock = pause_clock

    def _push(self, pipe: ImpairedPipe, data: bytes) -> None:
        frame = first_frame(data)
        stream = -1 if frame is None else frame[0]
        paused = self._pause_clock is not None and stream not in SETPOINT_IDS
        pipe.push(data, stream, self._clock(), self._pause_clock() if paused else None)

    def _release(self, pipe: ImpairedPipe) -> list[bytes]:
        if self._pause_clock is None:
            return pipe.release(self._clock())
        return pipe.release(self._clock(), self._pause_clock())

    def receive(self, data: bytes) -> None:
        """A datagram arrived at the vehicle's antenna."""
        self._push(self.up, data)

    def received(self) -> list[bytes]:
        """Return the datagrams the uplink hands to the vehicle now."""
        return self._release(self.up)

    def send(self, data: bytes) -> None:
        """A datagram leaves the vehicle."""
        self._push(self.down, data)

    def sendable(self) -> list[bytes]:
        """Return the datagrams the downlink delivers to the ground now."""
        return self._release(self.down)

    def restart(self) -> None:
        """The clock moved back (sim reset): re-time both pipes."""
        self.up.restart()
        self.down.restart()

    def counters(self) -> dict[str, int]:
        """Return both pipes' counters, prefixed up_ and down_, for the link stats."""
        out: dict[str, int] = {}
        for name, pipe in (("up", self.up), ("down", self.down)):
            c = pipe.counters
            out |= {f"{name}_lost": c.lost, f"{name}_overflow": c.overflow}
        return out
