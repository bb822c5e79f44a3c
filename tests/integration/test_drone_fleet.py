"""A fleet of real drone processes: distinct ids and ports, all states on Zenoh, lockstep, reset.

Each runs one vehicle per process and several (--vehicles-per-process), which no client may tell
apart, except that killing a process loses exactly the vehicles it ran.

The lockstep tests play the ground station's part of contract/simcontrol.py by hand: publish
ClockTick k, wait for every vehicle's state stamped tick k.
"""

from __future__ import annotations

import contextlib
import os
import queue
import socket
import time
from collections.abc import Iterator
from typing import Any

import pytest
from pymavlink.dialects.v20 import ardupilotmega as mavlink2

from tests.integration.pymavlink_gcs import PymavlinkGcs
from trisar_fleet.contract import keys
from trisar_fleet.contract.clock import ClockMode
from trisar_fleet.contract.linkstats import LinkStats
from trisar_fleet.contract.simcontrol import ClockTick, SimReset, VehicleStart
from trisar_fleet.contract.telemetry import VehicleTelemetry
from trisar_fleet.contract.zenoh_config import ZenohSettings

pytestmark = [pytest.mark.integration, pytest.mark.timeout(120)]


@pytest.fixture
def bus(zenoh_router: str) -> Iterator[Any]:
    """A client Zenoh session on the test's router."""
    from trisar_fleet.bus import open_session

    session = open_session(ZenohSettings(connect=(zenoh_router,)))
    try:
        yield session
    finally:
        session.close()


def _subscribe(session: Any, key: str, kind: type) -> tuple[queue.Queue, Any]:
    q: queue.Queue = queue.Queue()
    sub = session.declare_subscriber(key, lambda s: q.put(kind.decode(s.payload.to_bytes())))
    return q, sub


def _heartbeat_sysid(port: int, timeout_s: float = 5.0) -> int:
    """Listen on a GCS port and return the system id of the first heartbeat there."""
    parser = mavlink2.MAVLink(None)
    with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as s:
        s.bind(("127.0.0.1", port))
        s.settimeout(timeout_s)
        deadline = time.monotonic() + timeout_s
        while time.monotonic() < deadline:
            for msg in parser.parse_buffer(s.recv(2048)) or []:
                if msg.get_type() == "HEARTBEAT":
                    return msg.get_srcSystem()
    raise TimeoutError(f"no heartbeat on port {port}")


def _alive_tokens(bus: Any, fleet_name: str) -> set[str]:
    return {
        str(r.ok.key_expr)
        for r in bus.liveliness().get(keys.vehicles_alive(fleet_name), timeout=5.0)
        if r.ok
    }


def _thread_policies(pid: int) -> dict[int, int]:
    return {tid: os.sched_getscheduler(tid) for tid in map(int, os.listdir(f"/proc/{pid}/task"))}


@pytest.mark.parametrize("per_process", [1, 3])
def test_fleet_of_five_distinct_ids_ports_and_states(
    fleet, bus, fleet_name: str, per_process: int
) -> None:
    states: queue.Queue = queue.Queue()
    sub = bus.declare_subscriber(  # (key, state): each state on its own vehicle's key
        keys.vehicle_states(fleet_name),
        lambda s: states.put((str(s.key_expr), VehicleTelemetry.decode(s.payload.to_bytes()))),
    )
    launcher = fleet(count=5, vehicles_per_process=per_process)
    try:
        assert len(launcher.procs) == -(-5 // per_process)
        drones = launcher.drones
        assert [d.sysid for d in drones] == [1, 2, 3, 4, 5]
        base = drones[0].gcs_port
        assert [d.gcs_port for d in drones] == [base + 10 * i for i in range(5)]
        for d in drones:
            assert _heartbeat_sysid(d.gcs_port) == d.sysid
        for proc in launcher.procs:  # docs/scaling.md#zenoh: Zenoh's threads do not preempt
            policies = _thread_policies(proc.pid)
            assert policies.pop(proc.pid) == os.SCHED_OTHER  # the vehicle loop
            assert policies and set(policies.values()) == {os.SCHED_BATCH}
        seen: set[int] = set()
        deadline = time.monotonic() + 10.0
        while seen != {1, 2, 3, 4, 5} and time.monotonic() < deadline:
            with contextlib.suppress(queue.Empty):
                key, state = states.get(timeout=0.5)
                assert key == keys.vehicle_state(fleet_name, state.vehicle_id)
                seen.add(state.vehicle_id)
        assert seen == {1, 2, 3, 4, 5}
        assert _alive_tokens(bus, fleet_name) == {
            keys.vehicle_alive(fleet_name, i) for i in range(1, 6)
        }
        # Killing the first process loses exactly its vehicles; the others fly on.
        victim = launcher.process_of(0)
        victim.kill()
        victim.wait(timeout=10)
        lost = {d.sysid for d in drones if d.pid == victim.pid}
        assert lost == set(range(1, per_process + 1))
        assert launcher.alive() == [d.sysid not in lost for d in drones]
        survivors = {keys.vehicle_alive(fleet_name, i) for i in range(1, 6) if i not in lost}
        deadline = time.monotonic() + 5.0
        while _alive_tokens(bus, fleet_name) != survivors and time.monotonic() < deadline:
            time.sleep(0.1)
        assert _alive_tokens(bus, fleet_name) == survivors
        for d in drones:
            if d.sysid not in lost:
                assert _heartbeat_sysid(d.gcs_port) == d.sysid
    finally:
        sub.undeclare()


def _states_at(states: queue.Queue, tick: int, ids: set[int], timeout_s: float) -> dict:
    got: dict[int, VehicleTelemetry] = {}
    deadline = time.monotonic() + timeout_s
    while set(got) != ids:
        remaining = deadline - time.monotonic()
        if remaining <= 0:
            raise TimeoutError(f"tick {tick}: states of {ids - set(got)} missing")
        try:
            s = states.get(timeout=remaining)
        except queue.Empty:
            continue
        if s.tick == tick:
            got[s.vehicle_id] = s
    return got


@pytest.mark.parametrize("per_process", [1, 2])
def test_lockstep_ticks_setpoint_seqs_and_reset(
    fleet, bus, fleet_name: str, per_process: int
) -> None:
    states, sub = _subscribe(bus, keys.vehicle_states(fleet_name), VehicleTelemetry)
    stats, stats_sub = _subscribe(bus, keys.vehicle_stats(fleet_name, 1), LinkStats)
    clock = bus.declare_publisher(keys.sim_clock(fleet_name))
    reset = bus.declare_publisher(keys.sim_reset(fleet_name))
    launcher = fleet(count=2, clock=ClockMode.LOCKSTEP, vehicles_per_process=per_process)
    gcs = PymavlinkGcs(launcher.drones[0].gcs_host, launcher.drones[0].gcs_port)
    try:
        gcs.connect()
        time.sleep(0.3)  # no tick for a while: nothing may advance
        while not states.empty():
            assert states.get().sim_time_s == 0.0
        n = 50  # how fast lockstep ticks go is measured in benchmarks.episode, not here
        for k in range(n):
            clock.put(ClockTick(k, (k + 1) * 0.1).encode())
            got = _states_at(states, k, {1, 2}, 5.0)
            assert all(s.sim_time_s == pytest.approx((k + 1) * 0.1) for s in got.values())
        # A tick naming a setpoint sent after it: the drone waits for it, then advances.
        seq = gcs.mav.seq
        clock.put(ClockTick(n, (n + 1) * 0.1, {1: seq}).encode())
        time.sleep(0.2)  # the setpoint is late on purpose
        gcs.mav.set_position_target_local_ned_send(
            0, 1, 1, 1, 3527, 0, 0, 0, 1.0, 0, 0, 0, 0, 0, 0, 0
        )
        _states_at(states, n, {1, 2}, 5.0)
        # Reset vehicle 1 to (5, 5, 0) at sim time 0.
        reset.put(SimReset("ep", (VehicleStart(1, (5.0, 5.0, 0.0)),)).encode())
        deadline = time.monotonic() + 5.0
        while True:
            s = states.get(timeout=max(0.0, deadline - time.monotonic()))
            if s.vehicle_id == 1 and s.sim_time_s == 0.0:
                break
        assert s.pos_enu_m[0] == pytest.approx(5.0, abs=0.1)
        assert s.pos_enu_m[1] == pytest.approx(5.0, abs=0.1)
        # Only vehicle 1 was reset: its process-mate (K = 2) flies on from where it was.
        clock.put(ClockTick(n + 1, (n + 2) * 0.1).encode())
        got = _states_at(states, n + 1, {1, 2}, 5.0)
        assert got[2].sim_time_s == pytest.approx((n + 2) * 0.1)
        assert got[2].pos_enu_m[0] == pytest.approx(0.0, abs=0.1)
        last = None
        deadline = time.monotonic() + 5.0
        while last is None or last.counters["datagrams"] < 1:
            last = stats.get(timeout=max(0.0, deadline - time.monotonic()))
        assert last.counters["missed_setpoints"] == 0
    finally:
        gcs.close()
        for d in (sub, stats_sub, clock, reset):
            d.undeclare()


def test_lockstep_clock_stop_is_a_clear_error(fleet) -> None:
    launcher = fleet(count=1, clock=ClockMode.LOCKSTEP, extra_args=("--clock-timeout", "1"))
    proc = launcher.procs[0]
    assert proc.wait(timeout=15) == 1
