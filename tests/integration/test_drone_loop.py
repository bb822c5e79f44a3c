"""The drone loop's sim-control hand-overs and lockstep rules, in-process with a fake bus.

`drone` is a one-vehicle DroneProcess; `pair` runs two vehicles in one process (K = 2).
"""

from __future__ import annotations

import contextlib
import queue
import socket
import threading
import time
from collections.abc import Iterator

import numpy as np
import pytest
from pymavlink.dialects.v20 import ardupilotmega as mavlink2

import trisar_fleet.drone as drone_module
from tests.unit.fleet.test_mavlink_commands import FakeVehicle
from trisar_fleet.bus import Wakeup
from trisar_fleet.contract.linkstats import LinkStats
from trisar_fleet.contract.simcontrol import ClockTick, SimReset, SimWind, VehicleStart
from trisar_fleet.contract.telemetry import VehicleTelemetry
from trisar_fleet.drone import DroneConfig, DroneProcess
from trisar_fleet.vehicle.types import CommandOutcome, Vec3, VelocitySetpoint

pytestmark = [pytest.mark.integration, pytest.mark.timeout(30)]
WAIT_S = 0.5  # the setpoint wait, shortened; whatever it is, the drone waits that long


class LoopVehicle(FakeVehicle):
    """FakeVehicle plus time, reset and wind."""

    def __init__(self) -> None:
        super().__init__()
        self.sim_time_s = 0.0
        self.wind = (0.0, 0.0, 0.0)

    def advance_to(self, t: float) -> None:
        self.sim_time_s = t
        self._state = self._state._replace(sim_time_s=t)

    def reset(self, pos: Vec3, yaw: float = 0.0, battery_pct: float = 100.0) -> None:
        self.calls.append(("reset", pos))
        self.advance_to(0.0)

    def set_wind(self, wind: Vec3) -> None:
        self.wind = wind

    def set_velocity(self, sp: VelocitySetpoint) -> CommandOutcome:
        return self._do("velocity", sp)

    def gcs_heartbeat(self) -> None:
        pass


class FakeBus:
    """What Drone uses of DroneBus, with publishes recorded."""

    def __init__(self) -> None:
        self.ticks: queue.Queue = queue.Queue()
        self.resets: queue.Queue = queue.Queue()
        self.wakeup = Wakeup()
        self.states: list = []
        self.stats: list = []
        self.wind: SimWind | None = None

    def take_wind(self) -> SimWind | None:
        wind, self.wind = self.wind, None
        return wind

    def publish_state(self, vehicle_id: int, record: bytes) -> None:
        state = VehicleTelemetry.decode(record)
        assert state.vehicle_id == vehicle_id
        self.states.append(state)

    def publish_stats(self, s: LinkStats) -> None:
        self.stats.append(s)

    def close(self) -> None:
        self.wakeup.close()


def fake_process(port_base: int, count: int = 1) -> DroneProcess:
    """A DroneProcess of `count` LoopVehicles (instances 0 ..) on a FakeBus."""
    return DroneProcess(
        [DroneConfig(instance=i, mavlink_port_base=port_base) for i in range(count)],
        vehicle_factory=lambda c: LoopVehicle(),
        bus_factory=lambda c, ids: FakeBus(),
    )


UNKNOWN_COMMAND = 31000  # no handler anywhere: answered COMMAND_ACK UNSUPPORTED


def _send_unknown_command(gcs: socket.socket, sysid: int, port: int) -> None:
    mav = mavlink2.MAVLink(None, srcSystem=255, srcComponent=190)
    msg = mav.command_long_encode(sysid, 1, UNKNOWN_COMMAND, 0, 0, 0, 0, 0, 0, 0, 0)
    gcs.sendto(bytes(msg.pack(mav)), ("127.0.0.1", port))


def _unknown_command_acks(gcs: socket.socket) -> list:
    """Read datagrams (to gcs's timeout) until one holds ACKs of the unknown command; those."""
    parser = mavlink2.MAVLink(None)
    while True:
        acks = [
            m
            for m in parser.parse_buffer(gcs.recv(4096)) or []
            if m.get_type() == "COMMAND_ACK" and m.command == UNKNOWN_COMMAND
        ]
        if acks:
            return acks


@pytest.fixture
def drone(free_udp_port: int) -> Iterator[DroneProcess]:
    d = fake_process(free_udp_port)
    try:
        yield d
    finally:
        d.close()


def test_tick_advances_and_publishes_with_its_number(drone: DroneProcess) -> None:
    drone._step(ClockTick(0, 0.1))
    drone._step(ClockTick(1, 0.2))
    assert [(s.tick, s.sim_time_s) for s in drone.bus.states] == [(0, 0.1), (1, 0.2)]
    drone._step(ClockTick(1, 0.2))  # a repeated tick does not advance, still answers
    assert drone.drones[0].vehicle.sim_time_s == 0.2 and drone.bus.states[-1].tick == 1


def test_missing_setpoint_is_waited_for_boundedly_then_counted(
    drone: DroneProcess, monkeypatch: pytest.MonkeyPatch
) -> None:
    monkeypatch.setattr(drone_module, "SETPOINT_WAIT_S", WAIT_S)
    t0 = time.monotonic()
    drone._step(ClockTick(0, 0.1, {1: 77}))
    waited = time.monotonic() - t0
    # The floor is what a bounded wait guarantees whatever the load; that it ends at all is
    # the step returning (under the test's timeout), not a wall-clock ceiling.
    assert waited >= WAIT_S - 0.05
    assert drone.drones[0].missed_setpoints == 1 and drone.bus.states[-1].tick == 0
    assert drone.drones[0].stats(0.1).counters["missed_setpoints"] == 1


def test_reset_and_wind_are_applied_by_the_loop(drone: DroneProcess) -> None:
    drone.drones[0].vehicle.advance_to(5.0)
    drone.bus.wind = SimWind((3.0, 0.0, 0.0))
    drone.bus.resets.put(
        SimReset("e1", (VehicleStart(2, (9.0, 9.0, 0.0)), VehicleStart(1, (1.0, 2.0, 0.0))))
    )
    assert drone._sim_control() == drone.drones
    assert drone.drones[0].vehicle.wind == (3.0, 0.0, 0.0)
    assert ("reset", (1.0, 2.0, 0.0)) in drone.drones[0].vehicle.calls
    assert ("reset", (9.0, 9.0, 0.0)) not in drone.drones[0].vehicle.calls
    assert drone.drones[0].vehicle.sim_time_s == 0.0


@contextlib.contextmanager
def _lockstep_loop(drone: DroneProcess, timeout_s: float) -> Iterator[socket.socket]:
    """Run the drone's lockstep loop on a thread; yield a GCS socket bound to its address."""
    stop = threading.Event()
    loop = threading.Thread(target=drone._run_lockstep, args=(stop,), daemon=True)
    with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as gcs:
        gcs.bind(drone.drones[0].endpoint.config.gcs_address)
        gcs.settimeout(timeout_s)
        loop.start()
        try:
            yield gcs
        finally:
            stop.set()
            drone.bus.wakeup.poke()
            loop.join(timeout=5.0)


def _tick(drone: DroneProcess, k: int) -> None:
    """Hand the loop tick k (naming no setpoint) and wait (bounded) for its state."""
    drone.bus.ticks.put(ClockTick(k, 0.1 * (k + 1), {}))
    drone.bus.wakeup.poke()
    deadline = time.monotonic() + 5.0
    while (not drone.bus.states or drone.bus.states[-1].tick < k) and (time.monotonic() < deadline):
        time.sleep(0.001)


def test_command_right_after_a_lockstep_step_is_answered_without_another_tick(
    drone: DroneProcess,
) -> None:
    """After a step the drone waits for the next tick alone (tick_only_window); a command sent
    then must still be answered promptly, with no tick to wake the drone."""
    # Generous: a drone that answers only on its next tick never answers here (no tick
    # comes); how soon it answers is a latency figure, not a pass/fail line.
    with _lockstep_loop(drone, timeout_s=10.0) as gcs:
        _tick(drone, 0)
        assert drone.bus.states and drone.bus.states[-1].tick == 0
        _send_unknown_command(gcs, 1, drone.drones[0].endpoint.local_port)
        ack = _unknown_command_acks(gcs)[0]
    assert ack.result == mavlink2.MAV_RESULT_UNSUPPORTED
    assert drone.drones[0].vehicle.sim_time_s == pytest.approx(0.1)  # no tick: time stood still


def test_command_is_read_while_ticks_keep_the_drone_in_its_tick_only_wait(
    drone: DroneProcess, monkeypatch: pytest.MonkeyPatch
) -> None:
    """Ticks that name no setpoint (take-off) and come faster than the tick-only window must
    not leave the socket unread: the command (or a GCS heartbeat) is read on the next tick."""
    monkeypatch.setattr(drone_module, "TICK_ONLY_WAIT_S", 30.0)  # the window never runs out
    monkeypatch.setattr(drone_module, "TICK_ONLY_MAX_S", 30.0)
    with _lockstep_loop(drone, timeout_s=5.0) as gcs:
        _tick(drone, 0)
        _send_unknown_command(gcs, 1, drone.drones[0].endpoint.local_port)
        time.sleep(0.05)  # in the socket before the tick comes
        _tick(drone, 1)
        acks = _unknown_command_acks(gcs)  # a socket.timeout (5 s, no tick) fails the test
    assert [a.result for a in acks] == [mavlink2.MAV_RESULT_UNSUPPORTED]


def test_bad_input_to_one_vehicle_never_disturbs_its_process_mate(free_udp_port: int) -> None:
    """Two vehicles in one realtime loop; vehicle 1's socket gets a seeded flood of garbage,
    mutated frames, NaN setpoints and arm/land commands addressed to vehicle 2. Vehicle 2 sees
    none of it (counters, vehicle calls) and still answers a command of its own."""
    proc = fake_process(free_udp_port, count=2)
    one, two = proc.drones
    rng = np.random.default_rng(20261216)
    mav = mavlink2.MAVLink(None, srcSystem=255, srcComponent=190)
    for_two = [
        bytes(m.pack(mav))
        for m in (
            mav.command_long_encode(2, 1, 400, 0, 1, 21196, 0, 0, 0, 0, 0),
            mav.command_long_encode(2, 1, 21, 0, 0, 0, 0, 0, 0, 0, 0),
            mav.set_position_target_local_ned_encode(
                0, 0, 0, 1, 3527, 0, 0, 0, float("nan"), 0, 0, 0, 0, 0, 0, 0
            ),
        )
    ]
    flood = [rng.bytes(int(rng.integers(1, 300))) for _ in range(2000)]
    flood += [f[: int(rng.integers(1, len(f)))] for f in for_two * 50]  # truncated
    flood += for_two * 20
    stop = threading.Event()
    loop = threading.Thread(target=proc._run_realtime, args=(stop,), daemon=True)
    with (
        socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as gcs,
        socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as tx,
    ):
        gcs.bind(two.endpoint.config.gcs_address)
        gcs.settimeout(10.0)
        loop.start()
        try:
            for data in flood:
                tx.sendto(data, ("127.0.0.1", one.endpoint.local_port))
            deadline = time.monotonic() + 10.0
            while one.endpoint.counters.datagrams < len(flood) and time.monotonic() < deadline:
                time.sleep(0.01)
            _send_unknown_command(gcs, 2, two.endpoint.local_port)
            ack = _unknown_command_acks(gcs)[0]
        finally:
            stop.set()
            loop.join(timeout=5.0)
            proc.close()
    assert ack.get_srcSystem() == 2 and ack.result == mavlink2.MAV_RESULT_UNSUPPORTED
    assert one.endpoint.counters.datagrams == len(flood)
    assert one.endpoint.counters.other_target >= 40  # vehicle 2's commands, dropped by 1
    assert one.vehicle.calls == [] and two.vehicle.calls == []
    counters = two.endpoint.counters
    assert (counters.datagrams, counters.messages, counters.dropped) == (1, 1, 0)
