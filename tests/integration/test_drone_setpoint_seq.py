"""Lockstep setpoint wait over real UDP: a tick is satisfied by its setpoint or a newer one.

Regression of the wedge where a drone holding setpoint seq 142 waited for the 141 a tick named
(it had compared header seqs for equality), fell silent and stalled the fleet.
"""

from __future__ import annotations

import socket
import time
from collections.abc import Iterator

import pytest
from pymavlink.dialects.v20 import ardupilotmega as mavlink2

import trisar_fleet.drone as drone_module
from tests.integration.test_drone_loop import fake_process
from trisar_fleet.contract.simcontrol import ClockTick, SimReset, VehicleStart
from trisar_fleet.drone import DroneProcess

pytestmark = [pytest.mark.integration, pytest.mark.timeout(30)]

SHORT_WAIT_S = 0.5
# A tick answered without the bounded wait shows as missed_setpoints staying put (a wait that
# runs out is counted); how long a step takes on the wall clock is no test of it on a loaded
# machine, only a wait that ran out has a floor (SHORT_WAIT_S) that load cannot lower.


class Gcs:
    """A bare MAVLink sender with a settable header seq."""

    def __init__(self, port: int, sysid: int = 1) -> None:
        self.sock = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
        self.addr = ("127.0.0.1", port)
        self.sysid = sysid
        self.mav = mavlink2.MAVLink(None, srcSystem=255, srcComponent=190)

    def setpoint(self, seq: int) -> int:
        self.mav.seq = seq
        msg = self.mav.set_position_target_local_ned_encode(
            0,
            self.sysid,
            1,
            mavlink2.MAV_FRAME_LOCAL_NED,
            0b0000111111000111,
            0.0,
            0.0,
            0.0,
            1.0,
            0.0,
            0.0,
            0.0,
            0.0,
            0.0,
            0.0,
            0.0,
        )
        self.sock.sendto(bytes(msg.pack(self.mav)), self.addr)
        return seq


@pytest.fixture
def rig(free_udp_port: int, monkeypatch: pytest.MonkeyPatch) -> Iterator[tuple[DroneProcess, Gcs]]:
    monkeypatch.setattr(drone_module, "SETPOINT_WAIT_S", SHORT_WAIT_S)
    d = fake_process(free_udp_port)
    gcs = Gcs(d.drones[0].endpoint.local_port)
    try:
        yield d, gcs
    finally:
        gcs.sock.close()
        d.close()


def _timed_step(d: DroneProcess, tick: ClockTick) -> float:
    t0 = time.monotonic()
    d._step(tick)
    assert d.bus.states[-1].tick == tick.tick
    return time.monotonic() - t0


def _received(d: DroneProcess, count: int) -> None:
    deadline = time.monotonic() + 5.0
    while d.drones[0].endpoint.setpoints_received < count and time.monotonic() < deadline:
        d.drones[0].endpoint.drain()
    assert d.drones[0].endpoint.setpoints_received >= count


@pytest.mark.parametrize("seqs", [(141, 142), (255, 0), (10, 11, 12)])
def test_tick_naming_an_older_setpoint_than_held_is_answered_at_once(
    rig: tuple[DroneProcess, Gcs], seqs: tuple[int, ...]
) -> None:
    d, gcs = rig
    for s in seqs:
        gcs.setpoint(s)
    _timed_step(d, ClockTick(0, 0.1, {1: seqs[0]}))
    assert d.drones[0].endpoint.last_setpoint_seq == seqs[-1] and d.drones[0].missed_setpoints == 0


def test_setpoint_arriving_after_the_tick_is_waited_for(rig: tuple[DroneProcess, Gcs]) -> None:
    d, gcs = rig
    gcs.setpoint(40)
    _timed_step(d, ClockTick(0, 0.1, {1: 40}))
    gcs.setpoint(41)  # the tick names 42, still on its way: 41 is not enough
    assert _timed_step(d, ClockTick(1, 0.2, {1: 42})) >= SHORT_WAIT_S - 0.05
    assert d.drones[0].missed_setpoints == 1


def test_repeated_tick_is_answered_without_waiting(rig: tuple[DroneProcess, Gcs]) -> None:
    d, gcs = rig
    gcs.setpoint(7)
    _timed_step(d, ClockTick(0, 0.1, {1: 7}))
    gcs.setpoint(8)  # next step's setpoint overtakes the GCS's re-publication of tick 0
    _received(d, 2)
    _timed_step(d, ClockTick(0, 0.1, {1: 7}))
    assert d.drones[0].missed_setpoints == 0
    _timed_step(d, ClockTick(1, 0.2, {1: 8}))
    assert d.drones[0].vehicle.sim_time_s == 0.2 and d.drones[0].missed_setpoints == 0


def test_setpoint_held_from_before_a_reset_does_not_count(rig: tuple[DroneProcess, Gcs]) -> None:
    d, gcs = rig
    gcs.setpoint(90)
    _timed_step(d, ClockTick(0, 0.1, {1: 90}))
    gcs.setpoint(91)  # last of the old episode, received before the reset
    _received(d, 2)
    d.bus.resets.put(SimReset("e2", (VehicleStart(1, (0.0, 0.0, 0.0)),)))
    assert d._sim_control() == d.drones
    # the GCS seq went round while landing and resetting: 91 again is a new setpoint
    assert _timed_step(d, ClockTick(1, 0.1, {1: 91})) >= SHORT_WAIT_S - 0.05
    assert d.drones[0].missed_setpoints == 1
    gcs.setpoint(91)
    _timed_step(d, ClockTick(2, 0.2, {1: 91}))
    assert d.drones[0].missed_setpoints == 1


def test_two_vehicles_of_one_process_each_wait_for_their_own_setpoint(
    free_udp_port: int, monkeypatch: pytest.MonkeyPatch
) -> None:
    monkeypatch.setattr(drone_module, "SETPOINT_WAIT_S", SHORT_WAIT_S)
    proc = fake_process(free_udp_port, count=2)
    one, two = proc.drones
    gcs_one, gcs_two = Gcs(one.endpoint.local_port), Gcs(two.endpoint.local_port, 2)
    try:
        gcs_one.setpoint(5)
        gcs_two.setpoint(60)
        proc._step(ClockTick(0, 0.1, {1: 5, 2: 60}))
        assert (one.missed_setpoints, two.missed_setpoints) == (0, 0)
        gcs_one.setpoint(6)  # vehicle 2's setpoint for tick 1 never comes
        t0 = time.monotonic()
        proc._step(ClockTick(1, 0.2, {1: 6, 2: 61}))
        assert time.monotonic() - t0 >= drone_module.SETPOINT_WAIT_S - 0.05
        assert (one.missed_setpoints, two.missed_setpoints) == (0, 1)
        assert one.vehicle.sim_time_s == two.vehicle.sim_time_s == 0.2
        assert [(s.vehicle_id, s.tick) for s in proc.bus.states[-2:]] == [(1, 1), (2, 1)]
    finally:
        gcs_one.sock.close()
        gcs_two.sock.close()
        proc.close()
