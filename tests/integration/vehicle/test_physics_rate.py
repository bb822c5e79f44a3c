"""At half the physics rate the vehicle flies what it flies at the default, within what
docs/scaling.md#physics-rate states: take-off, a 10 m/s step north, a stop, a landing."""

from __future__ import annotations

import numpy as np

from tests.integration.vehicle.conftest import fly, take_off
from trisar_fleet.contract.personality import FlightMode
from trisar_fleet.contract.rates import DEFAULT_PHYSICS_HZ
from trisar_fleet.vehicle.types import Accepted, VehicleState, VelocitySetpoint
from trisar_fleet.vehicle.vehicle import Vehicle

NORTH = 1.5707963267948966


def _flight(physics_hz: float) -> tuple[np.ndarray, np.ndarray, VehicleState]:
    log: list[VehicleState] = []
    with Vehicle(yaw_enu_rad=NORTH, physics_hz=physics_hz) as v:
        take_off(v, each=log.append)
        fly(v, 10.0, VelocitySetpoint((0.0, 10.0, 0.0)), each=log.append)
        fly(v, 6.0, VelocitySetpoint((0.0, 0.0, 0.0)), each=log.append)
        assert v.set_mode(FlightMode.LAND) == Accepted()
        last = fly(v, 20.0, each=log.append)
    pos = np.array([s.pos_enu_m for s in log])
    vel = np.array([s.vel_enu_m_s for s in log])
    return pos, vel, last


def test_half_the_physics_rate_flies_within_a_sixth_of_a_metre_of_the_default() -> None:
    pos, vel, last = _flight(DEFAULT_PHYSICS_HZ)
    pos_half, vel_half, last_half = _flight(DEFAULT_PHYSICS_HZ / 2)
    assert pos.shape == pos_half.shape
    assert np.abs(pos - pos_half).max() < 0.16  # metres, over some 110 m flown
    assert np.abs(vel - vel_half).max() < 0.25  # m/s, at the step's corners
    assert vel_half[:, 1].max() < 10.1  # no overshoot of the 10 m/s asked, as at 200 Hz
    for state in (last, last_half):
        assert state.landed and not state.armed
        assert abs(state.pos_enu_m[2]) < 0.005  # resting on its feet at either rate
