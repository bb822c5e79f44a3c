"""Simulated seconds per wall second of one vehicle, beside bare JSBSim on the same model.

Rows: bare JSBSim stepping the project's quadcopter (no Python controller, motors at hover
thrust), the full vehicle hovering in GUIDED, and cruising at 10 m/s, each fed 10 Hz setpoints
like the ground station does. `--plot PATH` also writes the step responses (takeoff, then a
0 -> 10 m/s step north: velocity, attitude, altitude against time) as a PNG.

    python -m benchmarks.vehicle [--json] [--plot step.png] [--reps 7] [--sim-s 20]
"""

from __future__ import annotations

import math
from pathlib import Path
from typing import Any

import numpy as np

from benchmarks._common import emit, parser, print_table, stats_ms, time_ns
from trisar_fleet.contract.personality import FlightMode
from trisar_fleet.vehicle.control import GRAVITY_M_S2
from trisar_fleet.vehicle.fdm import QuadFdm
from trisar_fleet.vehicle.types import VehicleState, VelocitySetpoint
from trisar_fleet.vehicle.vehicle import Vehicle

STEP_S = 0.1
NORTH = math.pi / 2.0  # ENU yaw facing north


def _airborne(alt_m: float = 10.0) -> Vehicle:
    v = Vehicle(yaw_enu_rad=NORTH)
    v.advance_to(v.params.get("ARM_SETTLE_S"))
    v.set_mode(FlightMode.GUIDED)
    v.arm()
    v.takeoff(alt_m)
    v.advance_to(v.sim_time_s + 10.0)
    return v


def _fly(v: Vehicle, sim_s: float, sp: VelocitySetpoint) -> None:
    t_end = v.sim_time_s + sim_s
    while v.sim_time_s < t_end - 1e-9:
        v.set_velocity(sp)
        v.advance_to(v.sim_time_s + STEP_S)
        v.state()


def _bare(sim_s: float, reps: int) -> list[int]:
    with QuadFdm() as fdm:
        fdm.command(0.0, 0.0, 0.0, fdm.mass_kg * GRAVITY_M_S2, armed=True)
        n = round(sim_s / fdm.dt_s)
        fdm.step(n)  # warm-up
        return [time_ns(lambda: fdm.step(n))[0] for _ in range(reps)]


def bare_jsbsim_speedup(sim_s: float = 10.0, reps: int = 5) -> float:
    """Return bare JSBSim's median sim seconds per wall second: how fast this host is now."""
    return sim_s * 1e9 / float(np.median(_bare(sim_s, reps)))


def _vehicle(sim_s: float, reps: int, sp: VelocitySetpoint) -> list[int]:
    v = _airborne()
    try:
        _fly(v, sim_s, sp)  # warm-up (and, cruising, reach the speed)
        return [time_ns(lambda: _fly(v, sim_s, sp))[0] for _ in range(reps)]
    finally:
        v.close()


def measure(sim_s: float, reps: int) -> dict[str, Any]:
    """Return, per case, the timing statistics and sim seconds per wall second (median, p95)."""
    cases = {
        "bare JSBSim (no controller)": _bare(sim_s, reps),
        "vehicle hover (GUIDED 0 m/s)": _vehicle(sim_s, reps, VelocitySetpoint((0.0, 0.0, 0.0))),
        "vehicle cruise (GUIDED 10 m/s)": _vehicle(sim_s, reps, VelocitySetpoint((0.0, 10.0, 0.0))),
    }
    rows = []
    for name, samples in cases.items():
        st = stats_ms(samples)
        rows.append(
            {
                "case": name,
                **st,
                "sim_s": sim_s,
                "speedup_median": sim_s * 1e3 / st["median_ms"],
                "speedup_p95": sim_s * 1e3 / st["p95_ms"],
            }
        )
    return {"benchmark": "vehicle", "target_speedup": 200.0, "rows": rows}


def step_response(path: Path) -> dict[str, float]:
    """Fly takeoff then a 10 m/s step north, plot it to path; return the key figures."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    v = Vehicle(yaw_enu_rad=NORTH)
    log: list[VehicleState] = []
    v.advance_to(2.0)
    v.set_mode(FlightMode.GUIDED)
    v.arm()
    v.takeoff(10.0)
    t_step = 12.0
    while v.sim_time_s < 24.0 - 1e-9:
        if v.sim_time_s >= t_step - 1e-9:
            v.set_velocity(VelocitySetpoint((0.0, 10.0, 0.0)))
        v.advance_to(v.sim_time_s + v.period_s)
        log.append(v.state())
    v.close()
    t = [s.sim_time_s for s in log]
    fig, ax = plt.subplots(3, 1, sharex=True, figsize=(8, 8))
    ax[0].plot(t, [s.vel_enu_m_s[1] for s in log], label="v north")
    ax[0].plot(t, [s.vel_enu_m_s[2] for s in log], label="v up")
    ax[0].step([2.0, t_step, t[-1]], [0.0, 10.0, 10.0], where="post", ls="--", label="setpoint")
    ax[0].set_ylabel("m/s")
    ax[1].plot(t, [math.degrees(s.attitude_rpy_rad[0]) for s in log], label="roll")
    ax[1].plot(t, [math.degrees(s.attitude_rpy_rad[1]) for s in log], label="pitch")
    ax[1].set_ylabel("deg")
    ax[2].plot(t, [s.pos_enu_m[2] for s in log], label="altitude")
    ax[2].axhline(10.0, ls="--", color="grey")
    ax[2].set_ylabel("m")
    ax[2].set_xlabel("sim time (s)")
    for a in ax:
        a.legend(loc="lower right")
        a.grid(True)
    fig.suptitle("TriSAR quad: takeoff to 10 m at t=2 s, 0 -> 10 m/s north at t=12 s")
    fig.tight_layout()
    fig.savefig(path, dpi=100)
    plt.close(fig)
    after = [s for s in log if s.sim_time_s >= t_step]
    t90 = next(s.sim_time_s - t_step for s in after if s.vel_enu_m_s[1] >= 9.0)
    return {
        "t90_s": t90,
        "v_max_m_s": max(s.vel_enu_m_s[1] for s in after),
        "alt_dev_m": max(abs(s.pos_enu_m[2] - 10.0) for s in after),
    }


def _show(results: dict[str, Any]) -> None:
    print_table(
        f"One vehicle, sim seconds per wall second (target >= {results['target_speedup']:.0f}x)",
        ["case", "n", "sim s/rep", "median ms", "p95 ms", "x realtime (median)", "x (p95)"],
        [
            [
                r["case"],
                r["n"],
                r["sim_s"],
                r["median_ms"],
                r["p95_ms"],
                r["speedup_median"],
                r["speedup_p95"],
            ]
            for r in results["rows"]
        ],
    )
    if "step" in results:
        print(f"\nstep response written to {results['plot']}: {results['step']}")


def main(argv: list[str] | None = None) -> int:
    """Run the benchmark and print its table (or JSON)."""
    p = parser(__doc__.splitlines()[0])
    p.add_argument("--reps", type=int, default=7, help="timed repetitions (default %(default)s)")
    p.add_argument(
        "--sim-s",
        type=float,
        default=20.0,
        help="simulated seconds per repetition (default %(default)s)",
    )
    p.add_argument("--plot", type=Path, default=None, help="write the step-response PNG here")
    args = p.parse_args(argv)
    results = measure(args.sim_s, args.reps)
    if args.plot is not None:
        results["step"] = step_response(args.plot)
        results["plot"] = str(args.plot)
    emit(args.json, results, _show)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
