"""Helpers for flights of the real JSBSim vehicle: boot, take off, fly a setpoint for a while."""

from __future__ import annotations

from collections.abc import Callable, Iterator

import pytest

from trisar_fleet.contract.personality import FlightMode
from trisar_fleet.vehicle.types import Accepted, VehicleState, VelocitySetpoint
from trisar_fleet.vehicle.vehicle import Vehicle

STEP_S = 0.1  # the ground station's 10 Hz control step


def fly(
    vehicle: Vehicle,
    seconds: float,
    sp: VelocitySetpoint | None = None,
    each: Callable[[VehicleState], None] | None = None,
    must_accept: bool = True,
) -> VehicleState:
    """Advance `seconds` in 10 Hz steps, sending sp each step when given; return the last state.

    must_accept asserts every setpoint is accepted (off where a failsafe takes over).
    """
    t_end = vehicle.sim_time_s + seconds
    state = vehicle.state()
    while vehicle.sim_time_s < t_end - 1e-9:
        if sp is not None:
            outcome = vehicle.set_velocity(sp)
            assert outcome == Accepted() or not must_accept
        vehicle.advance_to(min(vehicle.sim_time_s + STEP_S, t_end))
        state = vehicle.state()
        if each is not None:
            each(state)
    return state


def take_off(
    vehicle: Vehicle,
    alt_m: float = 10.0,
    settle_s: float = 6.0,
    each: Callable[[VehicleState], None] | None = None,
) -> VehicleState:
    """Arm in GUIDED, take off to alt_m and let it settle; return the state."""
    vehicle.advance_to(vehicle.sim_time_s + vehicle.params.get("ARM_SETTLE_S"))
    assert vehicle.set_mode(FlightMode.GUIDED) == Accepted()
    assert vehicle.arm() == Accepted()
    assert vehicle.takeoff(alt_m) == Accepted()
    return fly(vehicle, alt_m / vehicle.params.get("TKOFF_SPEED") + settle_s, each=each)


@pytest.fixture
def vehicle() -> Iterator[Vehicle]:
    """A vehicle resting on the ground at the origin, facing north (ENU yaw pi/2)."""
    with Vehicle(start_enu_m=(0.0, 0.0, 0.0), yaw_enu_rad=1.5707963267948966) as v:
        yield v
