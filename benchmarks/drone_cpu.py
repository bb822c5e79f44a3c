"""CPU per hovering drone process in realtime at default telemetry rates, for 1, 10, 25 processes.

Each drone is a real `python -m trisar_fleet` process (JSBSim + autopilot + MAVLink endpoint +
Zenoh publisher) hovering at 10 m in GUIDED; this process plays the ground station (heartbeats
at 1 Hz, reads every datagram) and a Zenoh router, and reads each drone's utime + stime from
/proc/<pid>/stat over a window. The achieved real-time factor is sim time over wall time from the
drones' Zenoh states. Baselines in the same run, each one realtime process: bare JSBSim stepping
the same model at its physics rate, and the Vehicle (physics + autopilot) with no I/O at all.

    python -m benchmarks.drone_cpu [--counts 1,10,25] [--window-s 10] [--json]
"""

from __future__ import annotations

import os
import select
import socket
import subprocess
import sys
import threading
import time
import uuid
from typing import Any

import numpy as np
from pymavlink.dialects.v20 import ardupilotmega as mavlink2

from benchmarks._common import emit, parser, print_table
from trisar_fleet.contract import keys
from trisar_fleet.contract.launcher import FleetLauncher, FleetSpec
from trisar_fleet.contract.telemetry import VehicleTelemetry
from trisar_fleet.contract.zenoh_config import ZenohMode, ZenohSettings

TARGET_PCT = 3.0
CLK_TCK = os.sysconf("SC_CLK_TCK")
LOOP_HZ = 50.0


def cpu_s(pid: int) -> float:
    """Return utime + stime of a process, seconds (from /proc/<pid>/stat)."""
    with open(f"/proc/{pid}/stat", encoding="ascii") as f:
        fields = f.read().rsplit(")", 1)[1].split()
    return (int(fields[11]) + int(fields[12])) / CLK_TCK


# ---- baselines (run as child processes of this module) ------------------------------------


def _baseline(kind: str, duration_s: float) -> None:
    """Step bare JSBSim or the Vehicle in realtime at LOOP_HZ for duration_s; print sim time."""
    if kind == "fdm":
        from trisar_fleet.vehicle.fdm import QuadFdm

        fdm = QuadFdm()
        per_loop = round(fdm.dt_s**-1 / LOOP_HZ)
        advance = lambda t: fdm.step(per_loop)  # noqa: E731
    else:
        from trisar_fleet.vehicle.vehicle import Vehicle

        vehicle = Vehicle()
        advance = vehicle.advance_to
    t0 = time.monotonic()
    k = 0
    while (now := time.monotonic()) < t0 + duration_s:
        k += 1
        advance(k / LOOP_HZ)
        time.sleep(max(0.0, t0 + k / LOOP_HZ - time.monotonic()))
    print(k / LOOP_HZ / (now - t0), flush=True)


def measure_baseline(kind: str, window_s: float) -> dict[str, Any]:
    """Run one baseline process; return its CPU % of one core and real-time factor."""
    proc = subprocess.Popen(
        [
            sys.executable,
            "-m",
            "benchmarks.drone_cpu",
            "--baseline",
            kind,
            "--window-s",
            str(window_s + 2.0),
        ],
        stdout=subprocess.PIPE,
        text=True,
    )
    time.sleep(2.0)  # import and model load are not part of the steady state
    c0, w0 = cpu_s(proc.pid), time.monotonic()
    time.sleep(window_s)
    c1, w1 = cpu_s(proc.pid), time.monotonic()
    out, _ = proc.communicate(timeout=30)
    pct = 100.0 * (c1 - c0) / (w1 - w0)
    return {
        "case": f"baseline: {kind}",
        "procs": 1,
        "cpu_pct_median": pct,
        "cpu_pct_p95": pct,
        "cpu_pct_total": pct,
        "rtf_median": float(out.strip()),
        "rtf_min": float(out.strip()),
    }


# ---- drones ---------------------------------------------------------------------------------


class Gcs:
    """A minimal GCS for N drones: one bound UDP socket each, heartbeats, draining, commands."""

    def __init__(self, ports: list[int]) -> None:
        self.socks = []
        for port in ports:
            s = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
            s.bind(("127.0.0.1", port))
            s.setblocking(False)
            self.socks.append(s)
        self.mav = mavlink2.MAVLink(None, srcSystem=255, srcComponent=190)
        self.parsers = [mavlink2.MAVLink(None) for _ in ports]
        self.peers: list[tuple[str, int] | None] = [None] * len(ports)
        self.ready = [False] * len(ports)
        self.stop = threading.Event()

    def send(self, i: int, msg: Any) -> None:
        if self.peers[i] is not None:
            self.socks[i].sendto(bytes(msg.pack(self.mav)), self.peers[i])

    def pump(self, timeout_s: float) -> None:
        for s in select.select(self.socks, [], [], timeout_s)[0]:
            i = self.socks.index(s)
            while True:
                try:
                    data, addr = s.recvfrom(4096)
                except BlockingIOError:
                    break
                self.peers[i] = addr
                for m in self.parsers[i].parse_buffer(data) or []:
                    if m.get_type() == "SYS_STATUS":
                        self.ready[i] = bool(
                            m.onboard_control_sensors_health & mavlink2.MAV_SYS_STATUS_PREARM_CHECK
                        )

    def run(self) -> None:
        next_beat = 0.0
        while not self.stop.is_set():
            if time.monotonic() >= next_beat:
                next_beat = time.monotonic() + 1.0
                for i in range(len(self.socks)):
                    self.send(i, self.mav.heartbeat_encode(6, 8, 0, 0, 0))
            self.pump(0.05)

    def take_off(self, i: int) -> None:
        for cmd, params in ((176, (1, 4)), (400, (1,)), (22, (0, 0, 0, 0, 0, 0, 10.0))):
            p = [*params, *([0.0] * (7 - len(params)))]
            self.send(i, self.mav.command_long_encode(i + 1, 1, cmd, 0, *p))


def measure_fleet(count: int, window_s: float) -> dict[str, Any]:
    """Start `count` hovering drones; return CPU % per process and real-time factors."""
    from trisar_fleet.bus import open_session
    from trisar_fleet.contract.free_ports import free_port_block, free_tcp_endpoint

    endpoint = free_tcp_endpoint()
    router = open_session(ZenohSettings(mode=ZenohMode.ROUTER, listen=(endpoint,)))
    fleet = f"bench{uuid.uuid4().hex[:8]}"
    states: dict[int, VehicleTelemetry] = {}
    sub = router.declare_subscriber(
        keys.vehicle_states(fleet),
        lambda s: states.__setitem__(
            (t := VehicleTelemetry.decode(s.payload.to_bytes())).vehicle_id, t
        ),
    )
    base = free_port_block(count, 10)
    gcs = Gcs([base + 10 * i for i in range(count)])
    spec = FleetSpec(
        count=count,
        fleet=fleet,
        mavlink_port_base=base,
        zenoh_connect=(endpoint,),
        spawns=tuple((6.0 * i, 0.0, 0.0) for i in range(count)),
    )
    thread = threading.Thread(target=gcs.run, daemon=True)
    try:
        with FleetLauncher(spec, ready_timeout_s=120.0, stderr=subprocess.DEVNULL) as launcher:
            thread.start()
            deadline = time.monotonic() + 120.0
            pending = set(range(count))
            while pending and time.monotonic() < deadline:
                for i in [i for i in pending if gcs.ready[i]]:
                    gcs.take_off(i)
                    pending.discard(i)
                time.sleep(0.2)
            while time.monotonic() < deadline and not (
                len(states) == count and all(s.pos_enu_m[2] > 9.0 for s in states.values())
            ):
                time.sleep(0.2)
            hovering = sum(1 for s in states.values() if s.pos_enu_m[2] > 9.0 and s.armed)
            pids = [d.pid for d in launcher.drones]
            c0, s0, w0 = [cpu_s(p) for p in pids], dict(states), time.monotonic()
            time.sleep(window_s)
            c1, s1, w1 = [cpu_s(p) for p in pids], dict(states), time.monotonic()
    finally:
        gcs.stop.set()
        thread.join(timeout=5)
        sub.undeclare()
        router.close()
    pct = 100.0 * (np.asarray(c1) - np.asarray(c0)) / (w1 - w0)
    rtf = np.asarray([(s1[k].sim_time_s - s0[k].sim_time_s) / (w1 - w0) for k in s0 if k in s1])
    return {
        "case": f"drones hovering ({hovering}/{count})",
        "procs": count,
        "cpu_pct_median": float(np.median(pct)),
        "cpu_pct_p95": float(np.percentile(pct, 95)),
        "cpu_pct_total": float(pct.sum()),
        "rtf_median": float(np.median(rtf)),
        "rtf_min": float(rtf.min()),
    }


def show(results: dict[str, Any]) -> None:
    """Print the table."""
    rows = [
        [
            r["case"],
            r["procs"],
            r["cpu_pct_median"],
            r["cpu_pct_p95"],
            r["cpu_pct_total"],
            r["rtf_median"],
            r["rtf_min"],
        ]
        for r in results["rows"]
    ]
    print_table(
        f"CPU per drone process, realtime, window {results['window_s']:g} s "
        f"(target <= {TARGET_PCT:g} % of one core per drone)",
        ["case", "procs", "CPU %/proc median", "p95", "CPU % total", "RTF median", "RTF min"],
        rows,
    )


def main(argv: list[str] | None = None) -> int:
    """Run the baselines and the fleets; print one table."""
    p = parser(__doc__.splitlines()[0])
    p.add_argument("--counts", default="1,10,25", help="fleet sizes (default %(default)s)")
    p.add_argument("--window-s", type=float, default=10.0, help="measurement window per case")
    p.add_argument("--baseline", choices=["fdm", "vehicle"], help=argparse_hidden())
    args = p.parse_args(argv)
    if args.baseline:
        _baseline(args.baseline, args.window_s)
        return 0
    rows = [measure_baseline("fdm", args.window_s), measure_baseline("vehicle", args.window_s)]
    rows += [measure_fleet(int(n), args.window_s) for n in args.counts.split(",")]
    emit(args.json, {"window_s": args.window_s, "loop_hz": LOOP_HZ, "rows": rows}, show)
    return 0


def argparse_hidden() -> str:
    """Help text of the internal --baseline option."""
    import argparse

    return argparse.SUPPRESS


if __name__ == "__main__":
    sys.exit(main())
