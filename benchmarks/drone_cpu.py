"""Realtime hovering fleets at default telemetry rates: CPU, memory and start-up per vehicle.

Each fleet is N vehicles in N / K real `python -m trisar_fleet` processes (--vehicles-per-process
K; K = 1 is one process per drone), every vehicle its own MAVLink endpoint (own UDP port and
system id) and its own Zenoh keys, hovering at 10 m in GUIDED. This process plays one ground
station for all of them (one UDP socket per vehicle in one select loop, heartbeats at 1 Hz, every
datagram read, frame headers walked, SYS_STATUS decoded for readiness) and the Zenoh router, and
reads each process's utime + stime from /proc/<pid>/stat and its PSS from smaps_rollup over a
window. A vehicle's real-time factor is the slope of its Zenoh states' sim time against their
arrival time over the window. Start-up is launch to every vehicle streaming (a datagram heard from
each). Baselines in the same run: the host's speed (bare JSBSim, before and after the fleets);
bare JSBSim and the Vehicle without I/O, each one realtime process at the loop rate; and the
telemetry packing alone, pre-built layouts against pymavlink message objects, interleaved.

    python -m benchmarks.drone_cpu [--fleets 50:1,50:10,200:20] [--window-s 10] [--json]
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
from benchmarks.vehicle import bare_jsbsim_speedup
from trisar_fleet.contract import keys
from trisar_fleet.contract.argtypes import physics_rate
from trisar_fleet.contract.launcher import FleetLauncher, FleetSpec
from trisar_fleet.contract.rates import DEFAULT_PHYSICS_HZ
from trisar_fleet.contract.telemetry import VehicleTelemetry
from trisar_fleet.contract.zenoh_config import ZenohMode, ZenohSettings

TARGET_PCT = 0.5  # CPU per vehicle, % of one core (issue 12)
TARGET_START_S = 15.0  # start-up of 200 vehicles
CLK_TCK = os.sysconf("SC_CLK_TCK")
LOOP_HZ = 50.0
ALTITUDE_M = 10.0
FLEET_TIMEOUT_S = 300.0


def cpu_s(pid: int) -> float:
    """Return utime + stime of a process, seconds (from /proc/<pid>/stat)."""
    with open(f"/proc/{pid}/stat", encoding="ascii") as f:
        fields = f.read().rsplit(")", 1)[1].split()
    return (int(fields[11]) + int(fields[12])) / CLK_TCK


def pss_mb(pid: int) -> float:
    """Return a process's proportional set size (shared pages split among their users), MB."""
    with open(f"/proc/{pid}/smaps_rollup", encoding="ascii") as f:
        for line in f:
            if line.startswith("Pss:"):
                return int(line.split()[1]) / 1024
    return float("nan")


# ---- baselines (the realtime ones run as child processes of this module) ------------------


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
    run_s = str(window_s + 2.0)
    proc = subprocess.Popen(
        [sys.executable, "-m", "benchmarks.drone_cpu", "--baseline", kind, "--window-s", run_s],
        stdout=subprocess.PIPE,
        text=True,
    )
    time.sleep(2.0)  # import and model load are not part of the steady state
    c0, w0 = cpu_s(proc.pid), time.monotonic()
    time.sleep(window_s)
    c1, w1 = cpu_s(proc.pid), time.monotonic()
    out, _ = proc.communicate(timeout=30)
    pct = 100.0 * (c1 - c0) / (w1 - w0)
    rtf = float(out.strip())
    row = {"case": f"baseline: {kind}", "vehicles": 1, "procs": 1, "cpu_pct_vehicle": pct}
    return {**row, "rtf_min": rtf, "rtf_median": rtf}


def measure_packing(sim_s: float = 10.0, rounds: int = 6) -> dict[str, float]:
    """Return CPU ms per sim second of one endpoint's telemetry, layouts vs pymavlink objects.

    The same endpoint serves a hovering state at 50 Hz; the two packings alternate, rounds
    apart, so host drift hits both alike. The pymavlink side is the code before the layouts.
    """
    from trisar_fleet.contract.frames import DEFAULT_ORIGIN
    from trisar_fleet.contract.personality import Personality
    from trisar_fleet.mavlink.codec import FrameWriter
    from trisar_fleet.mavlink.endpoint import EndpointConfig, MavlinkEndpoint
    from trisar_fleet.vehicle.vehicle import Vehicle

    layouts = FrameWriter.send_fields

    def objects(self: FrameWriter, msg_id: int, fields: Any) -> None:
        self.send(mavlink2.mavlink_map[msg_id](*fields))

    vehicle = Vehicle()
    config = EndpointConfig(0, Personality.ARDUCOPTER, DEFAULT_ORIGIN, port_base=9)  # discard
    endpoint = MavlinkEndpoint(vehicle, config)
    state = vehicle.state()
    passes = [0]
    samples: dict[str, list[float]] = {"layouts": [], "pymavlink": []}
    try:
        for r in range(rounds):
            order = (("layouts", layouts), ("pymavlink", objects))
            for name, send in order if r % 2 == 0 else order[::-1]:
                FrameWriter.send_fields = send  # type: ignore[method-assign]
                c0 = time.process_time()
                for _ in range(round(sim_s * LOOP_HZ)):
                    passes[0] += 1
                    endpoint.service(state._replace(sim_time_s=passes[0] / LOOP_HZ), 0.0)
                samples[name].append(1e3 * (time.process_time() - c0) / sim_s)
    finally:
        FrameWriter.send_fields = layouts  # type: ignore[method-assign]
        endpoint.close()
        vehicle.close()
    return {name: float(np.median(v)) for name, v in samples.items()}


# ---- fleets ---------------------------------------------------------------------------------


def frame_ids(data: bytes) -> list[tuple[int, bytes]]:
    """Return (message id, payload) of every MAVLink 2 frame in a datagram, headers only."""
    out: list[tuple[int, bytes]] = []
    i = 0
    while i + 12 <= len(data) and data[i] == mavlink2.PROTOCOL_MARKER_V2:
        plen, flags = data[i + 1], data[i + 2]
        msg_id = data[i + 7] | data[i + 8] << 8 | data[i + 9] << 16
        out.append((msg_id, data[i + 10 : i + 10 + plen]))
        i += 12 + plen + (13 if flags & mavlink2.MAVLINK_IFLAG_SIGNED else 0)
    return out


class Gcs:
    """One ground station for N vehicles: a UDP socket each, one select loop, heartbeats."""

    def __init__(self, ports: list[int]) -> None:
        self.socks = []
        for port in ports:
            s = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
            s.setsockopt(socket.SOL_SOCKET, socket.SO_RCVBUF, 1 << 20)
            s.bind(("127.0.0.1", port))
            s.setblocking(False)
            self.socks.append(s)
        self.index = {s.fileno(): i for i, s in enumerate(self.socks)}
        self.mav = mavlink2.MAVLink(None, srcSystem=255, srcComponent=190)
        self.peers: list[tuple[str, int] | None] = [None] * len(ports)
        self.first_heard = [float("nan")] * len(ports)
        self.ready = [False] * len(ports)
        self.datagrams = 0
        self.stop = threading.Event()

    def send(self, i: int, msg: Any) -> None:
        peer = self.peers[i]
        if peer is not None:
            self.socks[i].sendto(bytes(msg.pack(self.mav)), peer)

    def pump(self, timeout_s: float) -> None:
        for s in select.select(self.socks, [], [], timeout_s)[0]:
            i = self.index[s.fileno()]
            while True:
                try:
                    data, addr = s.recvfrom(4096)
                except BlockingIOError:
                    break
                self.datagrams += 1
                if self.peers[i] is None:
                    self.peers[i], self.first_heard[i] = addr, time.monotonic()
                for msg_id, payload in frame_ids(data):
                    if msg_id == mavlink2.MAVLINK_MSG_ID_SYS_STATUS:
                        health = int.from_bytes(payload[8:12], "little")
                        self.ready[i] = bool(health & mavlink2.MAV_SYS_STATUS_PREARM_CHECK)

    def run(self) -> None:
        next_beat = 0.0
        while not self.stop.is_set():
            if time.monotonic() >= next_beat:
                next_beat = time.monotonic() + 1.0
                for i in range(len(self.socks)):
                    self.send(i, self.mav.heartbeat_encode(6, 8, 0, 0, 0))
            self.pump(0.05)

    def take_off(self, i: int) -> None:
        for cmd, params in ((176, (1, 4)), (400, (1,)), (22, (0, 0, 0, 0, 0, 0, ALTITUDE_M))):
            p = [*params, *([0.0] * (7 - len(params)))]
            self.send(i, self.mav.command_long_encode(i + 1, 1, cmd, 0, *p))

    def close(self) -> None:
        for s in self.socks:
            s.close()


class States:
    """Every vehicle's Zenoh states (sim time, arrival time) while recording, and the latest."""

    def __init__(self, router: Any, fleet: str) -> None:
        self.latest: dict[int, VehicleTelemetry] = {}
        self.track: dict[int, list[tuple[float, float]]] | None = None
        self._sub = router.declare_subscriber(keys.vehicle_states(fleet), self._on_state)

    def _on_state(self, sample: Any) -> None:
        t = VehicleTelemetry.decode(sample.payload.to_bytes())
        self.latest[t.vehicle_id] = t
        if self.track is not None:
            self.track.setdefault(t.vehicle_id, []).append((time.monotonic(), t.sim_time_s))

    def hovering(self) -> set[int]:
        return {i for i, t in self.latest.items() if t.armed and t.pos_enu_m[2] > 9.0}

    def rtfs(self) -> np.ndarray:
        """Return each vehicle's real-time factor over the recording: the slope of its sim
        time against arrival time (least squares, so the receiver's scheduling jitter on
        single samples does not bias it as a first-to-last difference would)."""
        out = []
        for samples in (self.track or {}).values():
            wall, sim = np.asarray(samples).T
            out.append(np.polyfit(wall - wall[0], sim, 1)[0])
        return np.asarray(out)

    def close(self) -> None:
        self._sub.undeclare()


def measure_fleet(
    count: int, per_process: int, window_s: float, physics_hz: float = DEFAULT_PHYSICS_HZ
) -> dict[str, Any]:
    """Start `count` vehicles, K per process, take them off; measure a hovering window."""
    from trisar_fleet.bus import open_session
    from trisar_fleet.contract.free_ports import free_port_block, free_tcp_endpoint

    endpoint = free_tcp_endpoint()
    router = open_session(ZenohSettings(mode=ZenohMode.ROUTER, listen=(endpoint,)))
    fleet = f"bench{uuid.uuid4().hex[:8]}"
    states = States(router, fleet)
    base = free_port_block(count, 10)
    gcs = Gcs([base + 10 * i for i in range(count)])
    spec = FleetSpec(
        count=count,
        fleet=fleet,
        mavlink_port_base=base,
        zenoh_connect=(endpoint,),
        spawns=tuple((6.0 * (i % 20), 6.0 * (i // 20), 0.0) for i in range(count)),
        vehicles_per_process=per_process,
        physics_hz=physics_hz,
    )
    thread = threading.Thread(target=gcs.run, daemon=True)
    thread.start()
    try:
        t_launch = time.monotonic()
        with FleetLauncher(spec, ready_timeout_s=FLEET_TIMEOUT_S, stderr=subprocess.DEVNULL) as la:
            t_ready = time.monotonic() - t_launch
            deadline = t_launch + FLEET_TIMEOUT_S
            while any(np.isnan(gcs.first_heard)) and time.monotonic() < deadline:
                time.sleep(0.05)
            start_s = float(np.nanmax(gcs.first_heard)) - t_launch
            t_takeoff = time.monotonic()
            commanded: dict[int, float] = {}
            while len(states.hovering()) < count and time.monotonic() < deadline:
                now = time.monotonic()
                for i in range(count):
                    again = now - commanded.get(i, -1e9) > 20.0 and i + 1 not in states.hovering()
                    if gcs.ready[i] and again:
                        gcs.take_off(i)
                        commanded[i] = now
                time.sleep(0.2)
            takeoff_s = time.monotonic() - t_takeoff
            hovering = len(states.hovering())
            pids = [p.pid for p in la.procs]
            states.track, g0 = {}, os.times()
            c0, w0 = [cpu_s(p) for p in pids], time.monotonic()
            time.sleep(window_s)
            c1, w1 = [cpu_s(p) for p in pids], time.monotonic()
            g1, rtf = os.times(), states.rtfs()
            mem = [pss_mb(p) for p in pids]
    finally:
        gcs.stop.set()
        thread.join(timeout=5)
        gcs.close()
        states.close()
        router.close()
    wall = w1 - w0
    proc_pct = 100.0 * (np.asarray(c1) - np.asarray(c0)) / wall
    own = (g1.user + g1.system - g0.user - g0.system) / wall * 100.0
    return {
        "case": f"{count} vehicles, {per_process} per process",
        "vehicles": count,
        "procs": len(pids),
        "hovering": hovering,
        "ready_s": t_ready,
        "start_s": start_s,
        "takeoff_s": takeoff_s,
        "cpu_pct_vehicle": float(proc_pct.sum() / count),
        "cpu_pct_total": float(proc_pct.sum()),
        "gcs_cpu_pct": own,
        "rtf_min": float(rtf.min()),
        "rtf_median": float(np.median(rtf)),
        "rtf_below_099": int((rtf < 0.99).sum()),
        "pss_mb_vehicle": float(np.sum(mem) / count),
    }


def show(results: dict[str, Any]) -> None:
    """Print the tables."""
    host = results["host_speed"]
    print(
        f"host speed: bare JSBSim {host['before']:.0f}x real time before the fleets, "
        f"{host['after']:.0f}x after"
    )
    pack = results["packing"]
    print(
        f"telemetry packing, one hovering vehicle at default rates: pre-built layouts "
        f"{pack['layouts']:.3f} ms CPU per sim second, pymavlink objects {pack['pymavlink']:.3f}"
    )
    nan = float("nan")
    rows = [
        [
            r["case"],
            r["vehicles"],
            r.get("hovering", 1),
            r["procs"],
            r.get("start_s", nan),
            r["cpu_pct_vehicle"],
            r.get("gcs_cpu_pct", nan),
            r["rtf_min"],
            r["rtf_median"],
            r.get("rtf_below_099", 0),
            r.get("pss_mb_vehicle", nan),
        ]
        for r in results["rows"]
    ]
    print_table(
        f"Realtime hovering at {results['physics_hz']:g} Hz physics, window "
        f"{results['window_s']:g} s (targets: CPU <= {TARGET_PCT:g} % "
        f"of one core per vehicle, every RTF >= 0.99, start-up of 200 <= {TARGET_START_S:g} s)",
        [
            "case",
            "vehicles",
            "hovering",
            "procs",
            "start-up s",
            "CPU %/vehicle",
            "GCS CPU %",
            "RTF min",
            "RTF median",
            "RTF < 0.99",
            "PSS MB/vehicle",
        ],
        rows,
    )


def main(argv: list[str] | None = None) -> int:
    """Run the baselines and the fleets; print one table."""
    p = parser(__doc__.splitlines()[0])
    p.add_argument(
        "--fleets",
        default="50:1,50:10,200:20",
        help="fleets as VEHICLES:PER_PROCESS, comma-separated (default %(default)s)",
    )
    p.add_argument("--window-s", type=float, default=10.0, help="measurement window per case")
    p.add_argument(
        "--physics-hz",
        type=physics_rate,
        default=DEFAULT_PHYSICS_HZ,
        metavar="HZ",
        help="the fleets' JSBSim rate, the baselines' staying at the default "
        "(default %(default)s; docs/scaling.md#physics-rate)",
    )
    p.add_argument("--baseline", choices=["fdm", "vehicle"], help=argparse_hidden())
    args = p.parse_args(argv)
    if args.baseline:
        _baseline(args.baseline, args.window_s)
        return 0
    fleets = [tuple(int(x) for x in f.split(":")) for f in args.fleets.split(",")]
    before = bare_jsbsim_speedup(5.0, 3)
    packing = measure_packing()
    rows = [measure_baseline("fdm", args.window_s), measure_baseline("vehicle", args.window_s)]
    for count, per_process in fleets:
        rows.append(measure_fleet(count, per_process, args.window_s, args.physics_hz))
        print(f"measured {rows[-1]['case']}", file=sys.stderr, flush=True)
    host = {"before": before, "after": bare_jsbsim_speedup(5.0, 3)}
    results = {
        "window_s": args.window_s,
        "loop_hz": LOOP_HZ,
        "physics_hz": args.physics_hz,
        "host_speed": host,
    }
    emit(args.json, {**results, "packing": packing, "rows": rows}, show)
    return 0


def argparse_hidden() -> str:
    """Help text of the internal --baseline option."""
    import argparse

    return argparse.SUPPRESS


if __name__ == "__main__":
    sys.exit(main())
