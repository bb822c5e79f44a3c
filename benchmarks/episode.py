"""Episodes on the JSBSim fleet: lockstep real-time factor beside the kinematic backend, scaling
with fleet size in both process layouts, and realtime setpoint latency and control-period jitter.

1. The default mission (metropolis, variant full) in lockstep, repeated on one fleet reset
   between episodes, in two layouts: one process per drone (the design's default) and the
   scaling table's second layout (3 + 2 vehicles on two cores). Wall time of the measured
   episode against its sim time (the real-time factor), the take-off phase and the process
   start-up apart; beside it, the kinematic backend flying the same episodes in the same run.
2. The scaling table, lockstep, for each fleet size (the metropolis for 5, then `scenario_gen`
   ring scenarios with 8 targets per 5 agents; episodes cut at --max-steps, medians of
   --scaling-repeats episodes on one fleet) and each layout:
   one process per vehicle, and at most K vehicles per process (--vehicles-per-process) in a
   number of processes the cores divide, so that every core steps as many. Per row: the
   processes, start-up (launch to every vehicle heard), the measured episode's real-time
   factor, the task allocation's wall time at its start (the GA: sim time stands still while
   it runs, and on an episode cut at 60 steps of 200 vehicles it is a tenth of the wall time)
   and the real-time factor of the flight alone (the episode without the allocation), the
   ground station's CPU per control step, the drones' CPU per vehicle (% of one
   core over the episode's wall time) and memory per vehicle (proportional set size, so shared
   libraries are counted once, summed over the drone processes).
3. Realtime mode (vehicles on the wall clock, GCS at 10 Hz wall): the control period's jitter
   over a realtime episode, then the setpoint-to-vehicle latency: from sending a velocity
   setpoint to the vehicle echoing it in POSITION_TARGET_LOCAL_NED (requested at 50 Hz, so the
   figure includes up to one 20 ms vehicle loop period; it bounds the one-way latency above).

The host's speed, bare JSBSim on the same model, is measured before and after the lockstep
episodes: on a shared machine it drifts by tens of percent within minutes.

    python -m benchmarks.episode [--repeats 3] [--sizes 5 10 25 50 100 200] [--max-steps 60]
                                 [--scaling-repeats 3]
                                 [--vehicles-per-process 20] [--no-realtime] [--json]
                                 [--plot scaling.png]
"""

from __future__ import annotations

import math
import select
import time
import uuid
from dataclasses import replace
from pathlib import Path
from typing import Any

import numpy as np

from benchmarks._common import emit, median_of, parser, print_table
from benchmarks.drone_cpu import cpu_s
from benchmarks.vehicle import bare_jsbsim_speedup
from trisar_fleet.contract.argtypes import physics_rate
from trisar_fleet.contract.clock import ClockMode
from trisar_fleet.contract.launcher import spread_cpus
from trisar_fleet.contract.rates import DEFAULT_PHYSICS_HZ
from trisar_gcs.episode.kinematic import KinematicFleet
from trisar_gcs.episode.loop import run_episode
from trisar_gcs.episode.variants import Variant
from trisar_gcs.experiments.scenario_gen import GenerateSpec, generate_scenario
from trisar_gcs.links.clock import RealtimeClock
from trisar_gcs.links.mavlink_link import POSITION_TARGET_LOCAL_NED_ID, message_interval_command
from trisar_gcs.mission.scenario import Scenario, default_scenario_path, load_scenario
from trisar_gcs.stack.stack import FleetStack, StackConfig

SEED = 1
ECHO_RATE_HZ = 50.0
ECHO_TOL_M_S = 1e-4
PROBE_SPEED_M_S = 0.2
REALTIME_STEPS = 150  # 15 s of wall time at 10 Hz for the jitter figures


def even_per_process(vehicles: int, most: int, cpus: int) -> int:
    """Return K <= most that puts the vehicles in a number of processes the CPUs divide.

    The launcher pins process p to CPU p mod cpus and a lockstep step waits for the slowest
    CPU: 50 vehicles at 20 per process (20, 20, 10) load one CPU with 30 and the other with 20,
    at 13 per process (4 processes) with 26 and 24.
    """
    processes = cpus * -(-vehicles // (cpus * most))
    return -(-vehicles // processes)


def _config(
    scenario: Scenario,
    lockstep: bool = True,
    per_process: int = 1,
    physics_hz: float = DEFAULT_PHYSICS_HZ,
) -> StackConfig:
    clock = ClockMode.LOCKSTEP if lockstep else ClockMode.REALTIME
    return StackConfig.for_scenario(
        scenario,
        f"bench{uuid.uuid4().hex[:8]}",
        clock=clock,
        vehicles_per_process=per_process,
        physics_hz=physics_hz,
    )


def _ids(scenario: Scenario) -> list[str]:
    return [a.agent_id for a in scenario.agents]


def pss_mb(pid: int) -> float:
    """Return a process's proportional set size, MB (shared pages split among their users)."""
    with open(f"/proc/{pid}/smaps_rollup", encoding="ascii") as f:
        for line in f:
            if line.startswith("Pss:"):
                return int(line.split()[1]) / 1024.0
    return math.nan


def _drones_cpu_s(pids: list[int]) -> float:
    return sum(cpu_s(pid) for pid in pids)


def lockstep_episodes(
    scenario: Scenario,
    repeats: int,
    per_process: int = 1,
    physics_hz: float = DEFAULT_PHYSICS_HZ,
) -> dict[str, Any]:
    """Fly `repeats` episodes on one lockstep fleet; return start-up and per-episode figures.

    CPU is counted over each measured episode (after take-off): the drone processes' from
    /proc, the ground station's own (all its threads, Zenoh's included) from time.process_time
    (nanoseconds: os.times counts 10 ms ticks, a sixth of a ms a step over 60 steps).
    """
    rows = []
    n = len(scenario.agents)
    with FleetStack(_config(scenario, per_process=per_process, physics_hz=physics_hz)) as stack:
        assert stack.launcher is not None
        pids = [proc.pid for proc in stack.launcher.procs]
        for r in range(repeats):
            stack.reset(f"bench-{r}")
            marks: dict[str, float] = {}

            def mark(phase: str, marks: dict[str, float] = marks) -> None:
                if phase == "mission":  # take-off done, the measured episode starts
                    marks.update(gcs=time.process_time(), drones=_drones_cpu_s(pids))

            fleet = stack.episode_fleet(_ids(scenario), land_at_finish=False, on_phase=mark)
            result = run_episode(scenario, Variant.FULL, SEED + r, fleet, backend="jsbsim")
            gcs_s = time.process_time() - marks["gcs"]
            drones_s = _drones_cpu_s(pids) - marks["drones"]
            timing = fleet.record_info()["timing"]
            steps = result.record.steps
            alloc_s = result.record.timing.allocation_ms / 1e3
            rows.append(
                {
                    "steps": steps,
                    "completed": result.record.completed,
                    "episode_sim_s": timing["episode_sim_s"],
                    "episode_wall_s": timing["episode_wall_s"],
                    "rtf": timing["real_time_factor"],
                    "allocation_ms": 1e3 * alloc_s,
                    "flight_rtf": timing["episode_sim_s"] / (timing["episode_wall_s"] - alloc_s),
                    "takeoff_sim_s": result.record.start_phase.sim_time_s,
                    "takeoff_wall_s": timing["start_phase_wall_s"],
                    "step_ms_median": result.record.timing.step_ms_median,
                    "gcs_cpu_ms_per_step": 1e3 * gcs_s / steps,
                    "drone_cpu_pct_per_vehicle": 100.0 * drones_s / timing["episode_wall_s"] / n,
                }
            )
        memory = sum(pss_mb(pid) for pid in pids)
        startup = stack.startup_wall_s
    return {
        "drones": n,
        "vehicles_per_process": per_process,
        "processes": len(pids),
        "startup_wall_s": startup,
        "memory_mb_per_vehicle": memory / n,
        "episodes": rows,
    }


def kinematic_episodes(scenario: Scenario, repeats: int) -> list[dict[str, Any]]:
    """The same episodes on the point-mass backend."""
    rows = []
    for r in range(repeats):
        fleet = KinematicFleet.for_scenario(scenario)
        t0 = time.perf_counter()
        result = run_episode(scenario, Variant.FULL, SEED + r, fleet, backend="kinematic")
        wall = time.perf_counter() - t0
        sim = result.record.steps * scenario.thresholds.dt_s
        rows.append(
            {
                "steps": result.record.steps,
                "episode_sim_s": sim,
                "episode_wall_s": wall,
                "rtf": sim / wall,
            }
        )
    return rows


def scaled_scenario(base: Scenario, n: int, max_steps: int) -> Scenario:
    """The metropolis for 5 agents, else a generated ring scenario; cut at max_steps."""
    scenario = (
        base
        if n == len(base.agents)
        else generate_scenario(
            base, GenerateSpec(agents=n, targets=max(8, 8 * n // 5)), np.random.default_rng(n)
        )
    )
    return replace(scenario, thresholds=replace(scenario.thresholds, max_steps=max_steps))


def realtime_figures(scenario: Scenario, max_steps: int, latency_s: float) -> dict[str, Any]:
    """Control-period jitter over a realtime episode, then setpoint-to-echo latencies."""
    scenario = replace(scenario, thresholds=replace(scenario.thresholds, max_steps=max_steps))
    with FleetStack(_config(scenario, lockstep=False)) as stack:
        fleet = stack.episode_fleet(_ids(scenario), land_at_finish=False)
        clock = stack.clock
        assert isinstance(clock, RealtimeClock)
        clock.restart()
        run_episode(scenario, Variant.FULL, SEED, fleet, backend="jsbsim")
        periods = np.asarray(clock.periods_s[1:])
        latencies = _echo_latencies(stack, scenario.thresholds.dt_s, latency_s)
    dt = scenario.thresholds.dt_s
    dev_ms = np.abs(periods - dt) * 1e3
    lat_ms = np.asarray(latencies) * 1e3
    return {
        "periods": int(periods.size),
        "period_ms_median": float(np.median(periods) * 1e3),
        "jitter_ms_p50": float(np.median(dev_ms)),
        "jitter_ms_p99": float(np.percentile(dev_ms, 99)),
        "jitter_ms_max": float(dev_ms.max()),
        "latency_samples": int(lat_ms.size),
        "latency_ms_p50": float(np.median(lat_ms)) if lat_ms.size else math.nan,
        "latency_ms_p99": float(np.percentile(lat_ms, 99)) if lat_ms.size else math.nan,
    }


def _echo_latencies(stack: FleetStack, dt_s: float, duration_s: float) -> list[float]:
    """Send alternating small north velocities at 10 Hz; time each until its echo comes back."""
    links = stack.links
    for link in links:
        link.command(message_interval_command(POSITION_TARGET_LOCAL_NED_ID, ECHO_RATE_HZ))
    latencies: list[float] = []
    next_s = time.monotonic()
    for k in range(int(duration_s / dt_s)):
        north = PROBE_SPEED_M_S if k % 2 else -PROBE_SPEED_M_S
        sent = {}
        for link in links:
            link.send_velocity((0.0, north, 0.0))
            sent[link.system_id] = time.monotonic()
        next_s += dt_s
        while sent and (left := next_s - time.monotonic()) > 0.0:
            select.select(links, [], [], left)
            for link in links:
                link.poll()
                echo, sysid = link.target_echo, link.system_id
                if (
                    sysid in sent
                    and echo is not None
                    and abs(echo[0] - north) < ECHO_TOL_M_S
                    and echo[3] >= sent[sysid]
                ):
                    latencies.append(echo[3] - sent.pop(sysid))
        if (left := next_s - time.monotonic()) > 0.0:
            time.sleep(left)
    return latencies


def _medians(rows: list[dict[str, Any]], *keys: str) -> list[float]:
    return [median_of(rows, key) for key in keys]


def _show(results: dict[str, Any]) -> None:
    kin = results["kinematic"]
    layouts = results["lockstep"]
    print_table(
        f"Default mission (metropolis, full), {len(layouts[0]['episodes'])} episodes, medians",
        [
            "backend",
            "drones",
            "processes",
            "start-up s",
            "take-off sim s",
            "take-off wall s",
            "episode sim s",
            "episode wall s",
            "real-time factor",
            "step ms",
            "GCS CPU ms/step",
            "drone CPU %/vehicle",
        ],
        [
            [
                "jsbsim lockstep",
                lock["drones"],
                lock["processes"],
                lock["startup_wall_s"],
                *_medians(
                    lock["episodes"],
                    "takeoff_sim_s",
                    "takeoff_wall_s",
                    "episode_sim_s",
                    "episode_wall_s",
                    "rtf",
                    "step_ms_median",
                    "gcs_cpu_ms_per_step",
                    "drone_cpu_pct_per_vehicle",
                ),
            ]
            for lock in layouts
        ]
        + [
            [
                "kinematic",
                layouts[0]["drones"],
                0,
                0.0,
                0.0,
                0.0,
                median_of(kin, "episode_sim_s"),
                median_of(kin, "episode_wall_s"),
                median_of(kin, "rtf"),
                math.nan,
                math.nan,
                math.nan,
            ],
        ],
    )
    for lock in layouts:
        each = ", ".join(f"{e['rtf']:.1f}" for e in lock["episodes"])
        print(f"{lock['processes']} processes: per episode {each}")
    print("target: jsbsim lockstep >= 50x real time\n")
    print_table(
        "Lockstep scaling (medians of --scaling-repeats episodes on one fleet, cut at "
        "--max-steps after take-off)",
        [
            "vehicles",
            "per process",
            "processes",
            "start-up s",
            "steps",
            "episode sim s",
            "real-time factor",
            "allocation ms",
            "flight alone x",
            "GCS CPU ms/step",
            "drone CPU %/vehicle",
            "memory MB/vehicle",
        ],
        [
            [
                s["drones"],
                s["vehicles_per_process"],
                s["processes"],
                s["startup_wall_s"],
                *_medians(
                    s["episodes"],
                    "steps",
                    "episode_sim_s",
                    "rtf",
                    "allocation_ms",
                    "flight_rtf",
                    "gcs_cpu_ms_per_step",
                    "drone_cpu_pct_per_vehicle",
                ),
                s["memory_mb_per_vehicle"],
            ]
            for s in results["scaling"]
        ],
    )
    print("targets: 50 vehicles >= 10x, 100 >= 5x, 200 >= 2x real time")
    ref = results["host_reference"]
    print(f"physics: JSBSim at {results['physics_hz']:g} Hz in the drones of both tables")
    print(
        f"host speed: bare JSBSim {ref['before']:.0f}x real time before the lockstep runs, "
        f"{ref['after']:.0f}x after (a quiet host gives about 900x; a shared host drifts, "
        f"and the episode figures with it)"
    )
    rt = results.get("realtime")
    if rt is None:
        return
    print()
    print_table(
        "Realtime mode, 5 drones, GCS at 10 Hz wall",
        [
            "periods",
            "period ms",
            "jitter p50 ms",
            "jitter p99 ms",
            "jitter max ms",
            "latency n",
            "latency p50 ms",
            "latency p99 ms",
        ],
        [
            [
                rt["periods"],
                rt["period_ms_median"],
                rt["jitter_ms_p50"],
                rt["jitter_ms_p99"],
                rt["jitter_ms_max"],
                rt["latency_samples"],
                rt["latency_ms_p50"],
                rt["latency_ms_p99"],
            ]
        ],
    )


def main() -> None:
    """Run every section and print (or --json) the results."""
    p = parser(__doc__.splitlines()[0])
    p.add_argument("--repeats", type=int, default=3, help="default-mission episodes (3)")
    p.add_argument(
        "--sizes",
        type=int,
        nargs="+",
        default=[5, 10, 25, 50, 100, 200],
        help="fleet sizes of the scaling table (5 10 25 50 100 200)",
    )
    p.add_argument(
        "--vehicles-per-process",
        type=int,
        default=20,
        metavar="K",
        help="the second layout of the scaling table: at most K vehicles per process, in a "
        "number of processes the cores divide, beside one per process (20; 1 gives only the "
        "one-per-process layout)",
    )
    p.add_argument(
        "--scaling-repeats",
        type=int,
        default=3,
        help="episodes per row of the scaling table, reset between them (3; medians shown)",
    )
    p.add_argument(
        "--max-steps",
        type=int,
        default=60,
        help="cut-off of the scaling episodes, steps (60)",
    )
    p.add_argument(
        "--latency-s",
        type=float,
        default=10.0,
        help="wall seconds of setpoint-latency probing (10)",
    )
    p.add_argument(
        "--physics-hz",
        type=physics_rate,
        default=DEFAULT_PHYSICS_HZ,
        metavar="HZ",
        help="the drones' JSBSim rate in the lockstep sections (default %(default)s; "
        "docs/scaling.md#physics-rate)",
    )
    p.add_argument("--no-realtime", action="store_true", help="skip the realtime section")
    p.add_argument(
        "--plot", type=Path, metavar="PNG", help="also draw the scaling table into this PNG"
    )
    args = p.parse_args()
    base = load_scenario(default_scenario_path())
    cpus = len(spread_cpus()) or 1  # the CPUs the launcher pins drones to in turn

    def layouts(vehicles: int) -> list[int]:  # one per process, then the even split
        return sorted({1, even_per_process(vehicles, args.vehicles_per_process, cpus)})

    before = bare_jsbsim_speedup()
    hz = args.physics_hz
    lockstep = [lockstep_episodes(base, args.repeats, k, hz) for k in layouts(len(base.agents))]
    kinematic = kinematic_episodes(base, args.repeats)
    scaling = [  # both layouts of a size back to back: the host drifts less between them
        lockstep_episodes(scaled_scenario(base, n, args.max_steps), args.scaling_repeats, k, hz)
        for n in args.sizes
        for k in layouts(n)
    ]
    results: dict[str, Any] = {
        "host_reference": {"before": before, "after": bare_jsbsim_speedup()},
        "physics_hz": hz,
        "lockstep": lockstep,
        "kinematic": kinematic,
        "scaling": scaling,
    }
    if args.plot is not None:
        from benchmarks.scaling_plot import plot_scaling  # matplotlib, only when drawn

        plot_scaling(scaling, results["host_reference"], args.plot)
    if not args.no_realtime:
        results["realtime"] = realtime_figures(base, REALTIME_STEPS, args.latency_s)
    emit(args.json, results, _show)


if __name__ == "__main__":
    main()
