"""The seam between the episode loop and a fleet backend.

The loop drives any fleet through `Fleet`; a backend (point-mass `KinematicFleet`, or a
MAVLink/Zenoh fleet of JSBSim drone processes) implements it and nothing else. The call order of
one episode is::

    fleet.snapshot()                 # states before the start phase (battery baseline)
    fleet.bring_to_start(start)      # kinematic: place; MAVLink: arm, take off to the ring
    loop k = 0..:                    # the measured episode, one control step each
        fleet.send_setpoints(v)      # (N, 3) ENU m/s; rows of dead vehicles are ignored
        snap = fleet.step(meanwhile) # advance one control step dt, return states at t(k+1);
                                     # meanwhile() (the fold of step k - 1) runs on the way
    fleet.finish()                   # land / hold; the fleet stays open
    fleet.record_info()              # what the record keeps about the backend (backend_info)
    fleet.close()                    # the owner closes (context manager)

Vehicle i of the fleet is agent i of the scenario (MAVLink system id i + 1); `vehicle_ids` must
equal the scenario's agent ids in order. A vehicle that is lost (link or battery) turns False in
`alive` and stays so; the loop re-allocates its targets. Pure: no sockets here.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from typing import Any, Protocol

import numpy as np


@dataclass(frozen=True, slots=True)
class FleetSnapshot:
    """The states of all N vehicles at one sim time (local ENU, SI), arrays read-only.

    Attributes:
        sim_time_s: the fleet's sim time of these states.
        pos_enu_m: (N, 3) positions.
        vel_enu_m_s: (N, 3) velocities.
        accel_enu_m_s2: (N, 3) accelerations.
        battery_pct: (N,) battery in [0, 100].
        alive: (N,) bool; False once a vehicle is lost (its other rows are its last known state).
    """

    sim_time_s: float
    pos_enu_m: np.ndarray
    vel_enu_m_s: np.ndarray
    accel_enu_m_s2: np.ndarray
    battery_pct: np.ndarray
    alive: np.ndarray

    def __post_init__(self) -> None:
        n = self.pos_enu_m.shape[0]
        shapes = (self.vel_enu_m_s.shape, self.accel_enu_m_s2.shape)
        if self.pos_enu_m.shape != (n, 3) or any(s != (n, 3) for s in shapes):
            raise ValueError("positions, velocities and accelerations must all be (N, 3)")
        if self.battery_pct.shape != (n,) or self.alive.shape != (n,):
            raise ValueError("battery_pct and alive must be (N,)")
        for a in (
            self.pos_enu_m,
            self.vel_enu_m_s,
            self.accel_enu_m_s2,
            self.battery_pct,
            self.alive,
        ):
            a.setflags(write=False)

    @property
    def count(self) -> int:
        """Number of vehicles N."""
        return int(self.pos_enu_m.shape[0])


class Fleet(Protocol):
    """What a backend offers the episode loop (see the module docstring for the call order)."""

    @property
    def vehicle_ids(self) -> tuple[str, ...]:
        """Agent ids in vehicle order (index i is MAVLink system id i + 1)."""
        ...

    def snapshot(self) -> FleetSnapshot:
        """Return the current states without advancing time."""
        ...

    def bring_to_start(self, start_enu_m: np.ndarray) -> FleetSnapshot:
        """Bring every vehicle to its start position (N, 3) and hover; return states there.

        Whatever this costs in sim time and battery is the start phase, recorded apart from the
        measured episode. Raises a TrisarError when a vehicle cannot be brought there.
        """
        ...

    def send_setpoints(self, vel_enu_m_s: np.ndarray) -> None:
        """Command every live vehicle's velocity (N, 3), ENU m/s, for the next control step."""
        ...

    def step(self, meanwhile: Callable[[], None] | None = None) -> FleetSnapshot:
        """Advance one control step (the scenario's dt) and return the states at its end.

        Lockstep backends publish the tick and wait (bounded) for every live vehicle; realtime
        ones wait for the next period. A vehicle that does not answer is marked not alive, or
        the backend raises ClockStalled if it cannot go on. `meanwhile`, work that needs none of
        this step's states, runs once during the step: a lockstep backend runs it while the
        vehicles compute, so it costs the step no wall time.
        """
        ...

    def finish(self) -> None:
        """End the mission: land (MAVLink) or stop (kinematic); bounded in time."""
        ...

    def record_info(self) -> dict[str, Any]:
        """Return what the episode's record keeps about this backend (its `backend_info`).

        JSON-able; wall-clock figures go under a "timing" key (the determinism check drops
        those), everything else must follow from the seed. Called once, after `finish`.
        """
        ...
