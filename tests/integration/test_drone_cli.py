"""`trisar fleet up` and `trisar drone` as a user runs them: endpoints printed, clean stop."""

from __future__ import annotations

import contextlib
import json
import os
import queue
import signal
import socket
import subprocess
import sys
import threading
import time
from pathlib import Path

import pytest
from pymavlink.dialects.v20 import ardupilotmega as mavlink2

from tests.conftest import find_free_port_block
from tests.integration.conftest import FleetFactory
from trisar_fleet.contract.clock import ClockMode

pytestmark = [pytest.mark.integration, pytest.mark.timeout(90)]


def _lines_until(proc: subprocess.Popen[str], marker: str, timeout_s: float) -> list[str]:
    """Read stdout lines (on a reader thread, so the wait is bounded) until one has marker."""
    assert proc.stdout is not None
    q: queue.Queue[str] = queue.Queue()
    reader = threading.Thread(target=lambda: [q.put(x) for x in proc.stdout], daemon=True)
    reader.start()
    _readers.append(reader)
    lines: list[str] = []
    deadline = time.monotonic() + timeout_s
    while not lines or marker not in lines[-1]:
        remaining = deadline - time.monotonic()
        assert remaining > 0, f"no {marker!r} in {lines}"
        with contextlib.suppress(queue.Empty):
            lines.append(q.get(timeout=remaining))
    return lines


_readers: list[threading.Thread] = []


def _close(proc: subprocess.Popen[str]) -> None:
    """Kill what is left of the process group, reap it, close its pipe."""
    with contextlib.suppress(ProcessLookupError):
        os.killpg(proc.pid, signal.SIGKILL)
    proc.wait(timeout=5)
    for reader in _readers:
        reader.join(timeout=5)
    _readers.clear()
    if proc.stdout is not None:
        proc.stdout.close()


def _gone(pid: int) -> bool:
    """Return True when pid no longer runs (absent or a zombie)."""
    try:
        with open(f"/proc/{pid}/stat", encoding="ascii") as f:
            return f.read().rsplit(")", 1)[1].split()[0] == "Z"
    except FileNotFoundError:
        return True


def test_fleet_up_prints_endpoints_and_stops_everything(
    fleet_name: str, zenoh_endpoint: str
) -> None:
    base = find_free_port_block(2, 10)
    proc = subprocess.Popen(
        [
            sys.executable,
            "-m",
            "trisar_gcs.cli.main",
            "fleet",
            "up",
            "--count",
            "2",
            "--fleet",
            fleet_name,
            "--mavlink-port-base",
            str(base),
            "--json",
            "--zenoh-listen",
            zenoh_endpoint,
        ],
        stdout=subprocess.PIPE,
        text=True,
        start_new_session=True,
    )
    try:
        lines = _lines_until(proc, "up:", 60.0)
        assert f"zenoh router listening on {zenoh_endpoint}" in lines[0]
        infos = [json.loads(x) for x in lines if x.startswith("{")]
        assert [i["sysid"] for i in infos] == [1, 2]
        assert [i["mavlink"] for i in infos] == [
            f"udpin:127.0.0.1:{base}",
            f"udpin:127.0.0.1:{base + 10}",
        ]
        proc.send_signal(signal.SIGTERM)
        assert proc.wait(timeout=20) == 0
        assert all(_gone(i["pid"]) for i in infos)
    finally:
        _close(proc)


def test_drones_stop_when_fleet_up_is_killed(fleet_name: str, zenoh_endpoint: str) -> None:
    base = find_free_port_block(1, 10)
    proc = subprocess.Popen(
        [
            sys.executable,
            "-m",
            "trisar_gcs.cli.main",
            "fleet",
            "up",
            "--count",
            "1",
            "--fleet",
            fleet_name,
            "--mavlink-port-base",
            str(base),
            "--json",
            "--zenoh-listen",
            zenoh_endpoint,
        ],
        stdout=subprocess.PIPE,
        text=True,
        start_new_session=True,
    )
    try:
        lines = _lines_until(proc, "up:", 60.0)
        pid = next(json.loads(x)["pid"] for x in lines if x.startswith("{"))
        proc.kill()  # no chance to clean up: the drone must notice by itself
        proc.wait(timeout=5)
        deadline = time.monotonic() + 10.0
        while not _gone(pid):
            assert time.monotonic() < deadline, "orphaned drone kept running"
            time.sleep(0.1)
    finally:
        _close(proc)


def test_trisar_drone_heartbeats_and_stops_on_sigint() -> None:
    base = find_free_port_block(1, 10)
    with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as gcs:
        gcs.bind(("127.0.0.1", base))
        gcs.settimeout(20.0)
        proc = subprocess.Popen(
            [
                sys.executable,
                "-m",
                "trisar_gcs.cli.main",
                "drone",
                "--instance",
                "0",
                "--mavlink-port-base",
                str(base),
                "--personality",
                "px4",
            ],
            stdout=subprocess.PIPE,
            text=True,
            start_new_session=True,
        )
        try:
            parser = mavlink2.MAVLink(None)
            hb = None
            while hb is None:
                for m in parser.parse_buffer(gcs.recv(2048)) or []:
                    if m.get_type() == "HEARTBEAT":
                        hb = m
            assert hb.autopilot == mavlink2.MAV_AUTOPILOT_PX4 and hb.get_srcSystem() == 1
            proc.send_signal(signal.SIGINT)
            assert proc.wait(timeout=15) == 0
        finally:
            _close(proc)


def _thread_cpus(pid: int) -> set[str]:
    tasks = Path(f"/proc/{pid}/task").iterdir()
    return {(t / "status").read_text().split("Cpus_allowed_list:")[1].split()[0] for t in tasks}


def test_drone_pinned_with_cpu_runs_every_thread_there(fleet: FleetFactory) -> None:
    cpu = max(os.sched_getaffinity(0))
    launcher = fleet(count=1, clock=ClockMode.LOCKSTEP, cpus=(cpu,))
    pid = launcher.drones[0].pid
    assert _thread_cpus(pid) == {str(cpu)}  # Zenoh's threads too, started after pinning
    assert len(os.listdir(f"/proc/{pid}/task")) > 1


def test_drone_refuses_a_cpu_it_may_not_use() -> None:
    bad = max(os.sched_getaffinity(0)) + 1000
    proc = subprocess.run(
        [sys.executable, "-m", "trisar_fleet", "--cpu", str(bad)],
        capture_output=True,
        text=True,
        timeout=60,
        check=False,
    )
    assert proc.returncode == 2
    assert f"cpu = {bad} is not one this process may run on" in proc.stderr
