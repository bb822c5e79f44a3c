"""Missions and goto on real drone processes over UDP, each beside a baseline of the same run.

1. A 4-waypoint 40 m square at 10 m/s in AUTO (ArduCopter AUTO, PX4 AUTO.MISSION): the
   distance to each waypoint when the vehicle reports MISSION_ITEM_REACHED, and the cross-track
   error of every position sample on the square's legs (median, p95). Baseline: the same square
   flown by the ground station, one goto per corner, the next on arrival within 2 m.
2. Goto settling time (sim seconds from the command until the vehicle stays within 1 m) for 20,
   50 and 100 m steps at 10 m/s. Baseline (ArduCopter): the ground station steering the same
   steps with 10 Hz velocity setpoints (proportional, capped at 10 m/s and by a 2.5 m/s^2 stop).
3. Mission upload of 100 and 700 waypoints over UDP, items per second: MAVSDK's mission_raw
   (the baseline) and pymavlink (this project's `trisar mission` client) on the same drone.

Positions and times are the vehicle's own (GLOBAL_POSITION_INT, time_boot_ms = sim time), so the
accuracy figures do not depend on --speedup; upload rates are wall-clock.

    python -m benchmarks.mission [--json] [--plot square.png] [--speedup 2] [--reps 5]
"""

from __future__ import annotations

import asyncio
import itertools
import math
import statistics
import subprocess
import sys
import time
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
from pymavlink.dialects.v20 import common as mavlink2

from benchmarks._common import emit, parser, print_table
from trisar_fleet.contract.frames import GeodeticOrigin, enu_to_geodetic, geodetic_to_enu
from trisar_fleet.contract.free_ports import free_port_block
from trisar_fleet.contract.launcher import FleetLauncher, FleetSpec
from trisar_fleet.contract.personality import FlightMode, Personality
from trisar_fleet.contract.ports import port_stride
from trisar_gcs.links.mavlink_link import MavlinkLink, mode_command
from trisar_gcs.links.navigator import Navigator
from trisar_gcs.plans import MissionType, Plan, PlanItem, load_plan
from trisar_gcs.plans.items import CMD_NAV_WAYPOINT
from trisar_gcs.plans.wire import to_wire

ORIGIN = GeodeticOrigin(47.397742, 8.545594, 488.0)
SQUARE_PLAN = Path(__file__).resolve().parents[1] / "mission_files" / "square.plan"
ALT_M = 10.0
SPEED_M_S = 10.0
ACCEPT_RADIUS_M = 2.0
SETTLE_RADIUS_M = 1.0
SETTLE_HOLD_S = 3.0
STEPS_M = (20.0, 50.0, 100.0)
UPLOAD_SIZES = (100, 700)
STEER_GAIN_PER_S = 1.0
STEER_DECEL_M_S2 = 2.5
STEER_RATE_HZ = 10.0


def _progress(text: str) -> None:
    print(f"[mission bench] {text}", file=sys.stderr, flush=True)


@dataclass
class Track:
    """Position samples (sim s, ENU m) recorded from GLOBAL_POSITION_INT while subscribed."""

    samples: list[tuple[float, float, float, float]] = field(default_factory=list)

    def take(self, msg: Any) -> None:
        east, north, _ = geodetic_to_enu(msg.lat / 1e7, msg.lon / 1e7, 0.0, ORIGIN)
        self.samples.append((msg.time_boot_ms / 1000.0, east, north, msg.relative_alt / 1000.0))

    def now_s(self) -> float:
        return self.samples[-1][0] if self.samples else 0.0

    def since(self, t0: float) -> list[tuple[float, float, float, float]]:
        return [s for s in self.samples if s[0] >= t0]


def _enu(item: PlanItem) -> tuple[float, float]:
    east, north, _ = geodetic_to_enu(item.x, item.y, 0.0, ORIGIN)
    return east, north


def _cross_track(samples: list[tuple[float, float, float, float]], a: Any, b: Any) -> list[float]:
    """Return each sample's distance from segment a-b (metres, horizontal)."""
    ax, ay = a
    bx, by = b
    dx, dy = bx - ax, by - ay
    length2 = dx * dx + dy * dy
    out = []
    for _, x, y, _ in samples:
        u = max(0.0, min(1.0, ((x - ax) * dx + (y - ay) * dy) / length2))
        out.append(math.hypot(x - (ax + u * dx), y - (ay + u * dy)))
    return out


class Drone:
    """One drone process and a Navigator on its link; a context manager that stops both."""

    def __init__(self, personality: Personality, speedup: float) -> None:
        base = free_port_block(1, port_stride(personality))
        spec = FleetSpec(
            count=1,
            personality=personality,
            speedup=speedup,
            mavlink_port_base=base,
            origin=ORIGIN,
        )
        self.launcher = FleetLauncher(spec, ready_timeout_s=60.0, stderr=subprocess.DEVNULL)
        self.launcher.start()
        d = self.launcher.drones[0]
        self.url = f"udpin:{d.gcs_host}:{d.gcs_port}"
        self.personality = personality
        self.link = MavlinkLink(self.url)
        self.link.wait_heartbeat(30.0)
        self.nav = Navigator(self.link)
        self.track = Track()
        self.link.subscribe(
            frozenset({mavlink2.MAVLINK_MSG_ID_GLOBAL_POSITION_INT}), self.track.take
        )

    def close_link(self) -> None:
        self.nav.close()
        self.link.close()

    def __enter__(self) -> Drone:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close_link()
        self.launcher.stop()


# -- 1. the square -----------------------------------------------------------------------------


def _square_auto(drone: Drone, plan: Plan) -> dict[str, Any]:
    nav = drone.nav
    nav.upload(plan, (MissionType.MISSION,))
    nav.arm_and_takeoff(ALT_M)
    t0 = drone.track.now_s()
    nav.start_mission()
    first = 1 if nav.home_at_seq0 else 0
    seqs = {first + k: item for k, item in enumerate(plan.mission)}
    corner_seqs = [s for s, item in seqs.items() if item.command == CMD_NAV_WAYPOINT]
    arrivals: dict[int, float] = {}
    reached_seen = 0
    deadline = time.monotonic() + 180.0
    while len(arrivals) < len(corner_seqs):
        if time.monotonic() > deadline:
            raise TimeoutError(
                f"{drone.personality.value}: square not flown; reached {nav.reached}"
            )
        nav.pump(0.02)
        for seq in nav.reached[reached_seen:]:
            if seq in corner_seqs and drone.track.samples:
                _, x, y, z = drone.track.samples[-1]
                cx, cy = _enu(seqs[seq])
                arrivals[seq] = math.sqrt((x - cx) ** 2 + (y - cy) ** 2 + (z - ALT_M) ** 2)
        reached_seen = len(nav.reached)
    corners = [_enu(seqs[s]) for s in corner_seqs]
    return _square_figures(drone.track.since(t0), corners, [arrivals[s] for s in corner_seqs])


def _square_goto(drone: Drone, plan: Plan) -> dict[str, Any]:
    nav = drone.nav
    nav.arm_and_takeoff(ALT_M)
    t0 = drone.track.now_s()
    corners_items = [i for i in plan.mission if i.command == CMD_NAV_WAYPOINT]
    arrivals = []
    for item in corners_items:
        nav.goto(item.x, item.y, ALT_M, speed_m_s=SPEED_M_S)
        arrivals.append(nav.wait_arrival(item.x, item.y, ALT_M, ACCEPT_RADIUS_M, 120.0))
    return _square_figures(drone.track.since(t0), [_enu(i) for i in corners_items], arrivals)


def _square_figures(
    samples: list[tuple[float, float, float, float]],
    corners: list[tuple[float, float]],
    arrivals: list[float],
) -> dict[str, Any]:
    legs = [((0.0, 0.0), corners[0]), *list(itertools.pairwise(corners))]
    # each sample is judged against the nearest leg of the square's path
    per_leg = np.array([_cross_track(samples, a, b) for a, b in legs])
    nearest = per_leg.min(axis=0) if per_leg.size else np.array([0.0])
    return {
        "arrival_m": arrivals,
        "xtrack_median_m": float(np.median(nearest)),
        "xtrack_p95_m": float(np.percentile(nearest, 95)),
        "samples": len(samples),
        "path_enu_m": [(s[1], s[2]) for s in samples],
    }


# -- 2. goto settling --------------------------------------------------------------------------


def _settle_time(drone: Drone, target_en: tuple[float, float], t0: float) -> float:
    """Pump until within SETTLE_RADIUS_M for SETTLE_HOLD_S; return entry time - t0 (sim s)."""
    entered: float | None = None
    deadline = time.monotonic() + 120.0
    while time.monotonic() < deadline:
        drone.nav.pump(0.02)
        if not drone.track.samples:
            continue
        t, x, y, z = drone.track.samples[-1]
        inside = math.sqrt((x - target_en[0]) ** 2 + (y - target_en[1]) ** 2 + (z - ALT_M) ** 2)
        if inside <= SETTLE_RADIUS_M:
            entered = t if entered is None else entered
            if t - entered >= SETTLE_HOLD_S:
                return entered - t0
        else:
            entered = None
    raise TimeoutError(f"{drone.personality.value}: no settling within 1 m of {target_en}")


def _goto_steps(drone: Drone, steer: Callable[[Drone, tuple[float, float]], None]) -> list[float]:
    """Fly each step north from the last hold point with `steer`; return the settling times."""
    drone.nav.arm_and_takeoff(ALT_M)
    north = 0.0
    times = []
    for step in STEPS_M:
        north += step
        target = (0.0, north)
        t0 = drone.track.now_s()
        steer(drone, target)
        times.append(_settle_time(drone, target, t0))
    return times


def _by_goto(drone: Drone, target: tuple[float, float]) -> None:
    lat, lon, _ = enu_to_geodetic((target[0], target[1], 0.0), ORIGIN)
    drone.nav.goto(lat, lon, ALT_M, speed_m_s=SPEED_M_S)


def _by_velocity(drone: Drone, target: tuple[float, float]) -> None:
    """Steer with GUIDED velocity setpoints until the vehicle holds within the settle radius."""
    link = drone.link
    link.command(mode_command(drone.personality, FlightMode.GUIDED))
    still = None
    deadline = time.monotonic() + 120.0
    while time.monotonic() < deadline:
        t, x, y, z = drone.track.samples[-1]
        error = (target[0] - x, target[1] - y, ALT_M - z)
        dist = math.sqrt(sum(e * e for e in error))
        speed = min(SPEED_M_S, STEER_GAIN_PER_S * dist, math.sqrt(2 * STEER_DECEL_M_S2 * dist))
        vel = tuple(e / dist * speed for e in error) if dist > 1e-6 else (0.0, 0.0, 0.0)
        link.send_velocity(vel)  # type: ignore[arg-type]
        drone.nav.pump(1.0 / (STEER_RATE_HZ * drone.launcher.spec.speedup))
        if dist <= SETTLE_RADIUS_M:
            still = t if still is None else still
            if t - still >= SETTLE_HOLD_S:
                return
        else:
            still = None


# -- 3. upload throughput ----------------------------------------------------------------------


def _grid(count: int) -> tuple[PlanItem, ...]:
    items = []
    for k in range(count):
        lat, lon, _ = enu_to_geodetic((5.0 * (k % 20), 5.0 * (k // 20), 0.0), ORIGIN)
        items.append(PlanItem(CMD_NAV_WAYPOINT, x=round(lat, 7), y=round(lon, 7), z=ALT_M))
    return tuple(items)


def _upload_pymavlink(drone: Drone, count: int, reps: int) -> list[float]:
    wire = to_wire(_grid(count), MissionType.MISSION, drone.nav.home_at_seq0)
    drone.nav.transfer.upload(MissionType.MISSION, wire)  # warm-up, not timed
    times = []
    for _ in range(reps):
        start = time.perf_counter()
        drone.nav.transfer.upload(MissionType.MISSION, wire)
        times.append(time.perf_counter() - start)
    return times


async def _upload_mavsdk(url: str, home_at_seq0: bool, sizes: tuple[int, ...], reps: int):  # type: ignore[no-untyped-def]
    from mavsdk.asyncio import ComponentType, Configuration, Mavsdk
    from mavsdk.asyncio.plugins.mission_raw import MissionItem, MissionRawAsync

    config = Configuration.create_with_component_type(ComponentType.GROUND_STATION)
    out: dict[int, list[float]] = {}
    async with Mavsdk(config) as sdk:
        await sdk.add_any_connection(url.replace("udpin:", "udpin://"))
        system = await sdk.first_autopilot(timeout_s=30.0)
        mission = MissionRawAsync(system)
        try:
            for count in sizes:
                wire = to_wire(_grid(count), MissionType.MISSION, home_at_seq0)
                items = [
                    MissionItem(
                        w.seq,
                        w.frame,
                        w.command,
                        w.current,
                        w.autocontinue,
                        w.param1,
                        w.param2,
                        w.param3,
                        w.param4,
                        w.x,
                        w.y,
                        w.z,
                        w.mission_type,
                    )
                    for w in wire
                ]
                out[count] = []
                await mission.upload_mission(items)  # warm-up, not timed
                for _ in range(reps):
                    start = time.perf_counter()
                    await mission.upload_mission(items)
                    out[count].append(time.perf_counter() - start)
        finally:
            mission.destroy()
    return out


def _upload_rows(personality: Personality, speedup: float, reps: int) -> list[dict[str, Any]]:
    rows = []
    with Drone(personality, speedup) as drone:
        ours = {n: _upload_pymavlink(drone, n, reps) for n in UPLOAD_SIZES}
        home = drone.nav.home_at_seq0
        drone.close_link()  # free the port for MAVSDK
        theirs = asyncio.run(_upload_mavsdk(drone.url, home, UPLOAD_SIZES, reps))
    for n in UPLOAD_SIZES:
        for client, times in (("MAVSDK mission_raw (baseline)", theirs[n]), ("pymavlink", ours[n])):
            med = statistics.median(times)
            rows.append(
                {
                    "personality": personality.value,
                    "items": n,
                    "client": client,
                    "median_s": med,
                    "p95_s": float(np.percentile(times, 95)),
                    "items_per_s": n / med,
                }
            )
    return rows


# -- the run -----------------------------------------------------------------------------------


def run(speedup: float, reps: int) -> dict[str, Any]:
    """Measure everything; returns the rows of the three tables."""
    plan = load_plan(SQUARE_PLAN)
    square = []
    for personality in Personality:
        for how, fly in (
            ("AUTO mission", _square_auto),
            ("goto per corner (baseline)", _square_goto),
        ):
            _progress(f"square, {personality.value}, {how}")
            with Drone(personality, speedup) as drone:
                square.append({"personality": personality.value, "how": how, **fly(drone, plan)})
    settle = []
    for personality, how, steer in (
        (Personality.ARDUCOPTER, "goto (vehicle position control)", _by_goto),
        (Personality.ARDUCOPTER, "ground velocity steering (baseline)", _by_velocity),
        (Personality.PX4, "goto (vehicle position control)", _by_goto),
    ):
        _progress(f"goto steps, {personality.value}, {how}")
        with Drone(personality, speedup) as drone:
            times = _goto_steps(drone, steer)
        settle.append({"personality": personality.value, "how": how, "settle_s": times})
    uploads = []
    for personality in Personality:
        _progress(f"uploads, {personality.value}")
        uploads.extend(_upload_rows(personality, speedup, reps))
    return {"speedup": speedup, "square": square, "settle": settle, "uploads": uploads}


def _show(results: dict[str, Any]) -> None:
    print_table(
        f"4-waypoint 40 m square at {SPEED_M_S:.0f} m/s (distance at MISSION_ITEM_REACHED / "
        "arrival; cross-track over every sample)",
        ["personality", "flown by", "arrival m (wp1..4)", "xtrack median m", "xtrack p95 m", "n"],
        [
            [
                r["personality"],
                r["how"],
                " ".join(f"{a:.2f}" for a in r["arrival_m"]),
                r["xtrack_median_m"],
                r["xtrack_p95_m"],
                r["samples"],
            ]
            for r in results["square"]
        ],
    )
    print()
    print_table(
        f"Settling time to within {SETTLE_RADIUS_M:.0f} m (sim s), steps north at "
        f"{SPEED_M_S:.0f} m/s",
        ["personality", "flown by", *(f"{s:.0f} m" for s in STEPS_M)],
        [[r["personality"], r["how"], *r["settle_s"]] for r in results["settle"]],
    )
    print()
    print_table(
        "Mission upload over UDP (wall clock)",
        ["personality", "items", "client", "median s", "p95 s", "items/s"],
        [
            [r["personality"], r["items"], r["client"], r["median_s"], r["p95_s"], r["items_per_s"]]
            for r in results["uploads"]
        ],
    )


def _plot(results: dict[str, Any], path: Path) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(1, 2, figsize=(11, 5.5), sharey=True)
    for ax, personality in zip(axes, Personality, strict=True):
        for r in results["square"]:
            if r["personality"] == personality.value:
                xs, ys = zip(*r["path_enu_m"], strict=True)
                ax.plot(xs, ys, label=r["how"])
        ax.plot([0, 0, 40, 40, 0], [0, 40, 40, 0, 0], "k--", lw=0.8, label="planned")
        ax.set_title(personality.value)
        ax.set_xlabel("east (m)")
        ax.set_aspect("equal")
        ax.grid(True)
        ax.legend(loc="center", fontsize=8)
    axes[0].set_ylabel("north (m)")
    fig.suptitle(f"40 m square at {SPEED_M_S:.0f} m/s: AUTO mission vs ground gotos")
    fig.tight_layout()
    fig.savefig(path, dpi=100)
    plt.close(fig)


def main(argv: list[str] | None = None) -> int:
    """Run the benchmark and print its tables (or JSON)."""
    p = parser(__doc__.splitlines()[0])
    p.add_argument(
        "--speedup", type=float, default=2.0, help="drone clock x wall (default %(default)s)"
    )
    p.add_argument(
        "--reps", type=int, default=5, help="uploads per size and client (default %(default)s)"
    )
    p.add_argument("--plot", type=Path, default=None, help="also write the square tracks as a PNG")
    args = p.parse_args(argv)
    results = run(args.speedup, args.reps)
    if args.plot is not None:
        _plot(results, args.plot)
    for r in results["square"]:
        r.pop("path_enu_m")
    emit(args.json, results, _show)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
