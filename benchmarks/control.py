"""One control step (PSO + repulsion) for 5, 100 and 1000 agents, beside a per-agent Python loop.

Both run the same algorithm (P = 10 fresh candidates, K = 5 iterations, neighbour and obstacle
penalties, linear repulsion, clamp to v_max) on the same state: agents and their targets drawn
uniformly in the metropolis's airspace (80 x 80 m, z 5..40 m, around its four offices), so the
larger fleets are crowded and the penalty and repulsion paths are exercised. The baseline is the
loop a user would write: per agent, numpy over its candidates and all neighbours. Wall time
(perf_counter_ns) is the figure; this process's CPU time (process_time_ns) beside it shows how
much of a wall median is the shared machine's load. Targets: 5 agents <= 0.5 ms, 100 agents
<= 5 ms (median). A second table times one step of every registered avoidance level (the
registry's own step functions, `off` the baseline) on the same states with velocities drawn,
for 5, 20 and 100 agents.

    python -m benchmarks.control [--sizes 5 100 1000] [--level-sizes 5 20 100] [--json]
"""

from __future__ import annotations

import os
import time
from typing import Any

import numpy as np

from benchmarks._common import emit, parser, print_table, stats_ms, time_ns
from trisar_gcs.control.config import ControlConfig, ControlInput
from trisar_gcs.control.registry import CONTROLLERS
from trisar_gcs.control.step import control_step
from trisar_gcs.episode.loop import control_config
from trisar_gcs.mission.scenario import default_scenario_path, load_scenario

HALF_SIDE_M = 40.0
ALT_M = (5.0, 40.0)
WARMUP = 3
TARGET_MS = {5: 0.5, 100: 5.0}
BUDGET_NS = 2e9  # per implementation and size, after warm-up
MIN_REPS, MAX_REPS = 5, 2000


def _state(n: int, rng: np.random.Generator) -> tuple[np.ndarray, np.ndarray]:
    lo = np.array([-HALF_SIDE_M, -HALF_SIDE_M, ALT_M[0]])
    hi = np.array([HALF_SIDE_M, HALF_SIDE_M, ALT_M[1]])
    return rng.uniform(lo, hi, (n, 3)), rng.uniform(lo, hi, (n, 3))


def _clamp(v: np.ndarray, v_max: float) -> np.ndarray:
    speed = np.linalg.norm(v, axis=-1, keepdims=True)
    return v * np.minimum(1.0, v_max / np.maximum(speed, 1e-12))


def naive_step(
    pos: np.ndarray, tgt: np.ndarray, cfg: ControlConfig, rng: np.random.Generator
) -> np.ndarray:
    """The same control step as a per-agent Python loop (the baseline)."""
    pso, av, dt, v_max = cfg.pso, cfg.avoidance, cfg.dt_s, cfg.v_max_m_s
    lo, hi = cfg.boxes.min_enu_m - av.d_safe_m, cfg.boxes.max_enu_m + av.d_safe_m
    out = np.zeros_like(pos)
    for k in range(pos.shape[0]):
        others = np.delete(pos, k, axis=0)

        def cost(v: np.ndarray, k: int = k, others: np.ndarray = others) -> np.ndarray:
            q = pos[k] + v * dt
            c = np.linalg.norm(q - tgt[k], axis=1)
            near = np.linalg.norm(q[:, None, :] - others[None], axis=2) < av.d_safe_m
            inside = np.all((q[:, None, :] >= lo) & (q[:, None, :] <= hi), axis=2)
            return c + pso.collision_penalty * (near.sum(1) + inside.sum(1))

        d = tgt[k] - pos[k]
        dist = np.linalg.norm(d)
        base = d / max(dist, 1e-12) * min(v_max, dist)
        v = _clamp(base + rng.normal(0.0, pso.noise_std_m_s, (pso.particles, 3)), v_max)
        pb, pc = v.copy(), cost(v)
        for _ in range(pso.iterations):
            g = pb[np.argmin(pc)]
            r1, r2 = rng.random((pso.particles, 1)), rng.random((pso.particles, 1))
            v = _clamp(pso.inertia * v + pso.c1 * r1 * (pb - v) + pso.c2 * r2 * (g - v), v_max)
            c = cost(v)
            better = c < pc
            pb[better], pc[better] = v[better], c[better]
        rep = np.zeros(3)
        for j in range(pos.shape[0]):
            dj = np.linalg.norm(pos[k] - pos[j])
            if j != k and 0 < dj < av.d_safe_m:
                rep += (pos[k] - pos[j]) / dj * av.k_rep_m_s * (av.d_safe_m - dj) / av.d_safe_m
        for b in range(cfg.boxes.count):
            near_pt = np.clip(pos[k], cfg.boxes.min_enu_m[b], cfg.boxes.max_enu_m[b])
            db = np.linalg.norm(pos[k] - near_pt)
            if 0 < db < av.d_safe_m:
                rep += (pos[k] - near_pt) / db * av.k_rep_m_s * (av.d_safe_m - db) / av.d_safe_m
        out[k] = _clamp(pb[np.argmin(pc)] + rep, v_max)
    return out


def _time(fn: Any) -> tuple[list[int], list[int], float]:
    """Return wall ns, this process's CPU ns per call, and the mean commanded speed."""
    for _ in range(WARMUP):
        fn()
    wall: list[int] = []
    cpu: list[int] = []
    speeds: list[float] = []
    while (len(wall) < MIN_REPS or sum(wall) < BUDGET_NS) and len(wall) < MAX_REPS:
        c0 = time.process_time_ns()
        ns, v = time_ns(fn)
        cpu.append(time.process_time_ns() - c0)
        wall.append(ns)
        speeds.append(float(np.linalg.norm(v, axis=1).mean()))
    return wall, cpu, float(np.mean(speeds))


def bench(sizes: list[int]) -> list[dict[str, Any]]:
    """Time both implementations for each fleet size."""
    cfg = control_config(load_scenario(default_scenario_path()))
    rows = []
    for n in sizes:
        pos, tgt = _state(n, np.random.default_rng(n))
        has = np.ones(n, dtype=bool)
        rng = np.random.default_rng(0)
        ours, ours_cpu, ours_speed = _time(
            lambda pos=pos, tgt=tgt, has=has, rng=rng: control_step(pos, tgt, has, cfg, rng)
        )
        base, base_cpu, base_speed = _time(
            lambda pos=pos, tgt=tgt, rng=rng: naive_step(pos, tgt, cfg, rng)
        )
        v, b = stats_ms(ours), stats_ms(base)
        rows.append(
            {
                "agents": n,
                "controller": v,
                "per_agent_loop": b,
                "controller_cpu": stats_ms(ours_cpu),
                "per_agent_loop_cpu": stats_ms(base_cpu),
                "speedup": b["median_ms"] / v["median_ms"],
                "mean_speed_m_s": {"controller": ours_speed, "per_agent_loop": base_speed},
                "target_median_ms": TARGET_MS.get(n),
            }
        )
    return rows


def bench_levels(sizes: list[int]) -> list[dict[str, Any]]:
    """Time one step of every registered controller for each fleet size."""
    cfg = control_config(load_scenario(default_scenario_path()))
    rows = []
    for n in sizes:
        gen = np.random.default_rng(100 + n)
        pos, tgt = _state(n, gen)
        state = ControlInput(pos, gen.uniform(-5, 5, (n, 3)), tgt, np.ones(n, dtype=bool))
        row: dict[str, Any] = {"agents": n}
        for name, c in CONTROLLERS.items():
            rng = np.random.default_rng(0)
            wall, _, _ = _time(lambda c=c, rng=rng, st=state: c.step(st, cfg, rng))
            row[name] = stats_ms(wall)
        rows.append(row)
    return rows


def _show(results: dict[str, Any]) -> None:
    rows = []
    for r in results["control_step"]:
        target = r["target_median_ms"]
        ok = (
            ""
            if target is None
            else ("met" if r["controller"]["median_ms"] <= target else "MISSED")
        )
        rows.append(
            [
                r["agents"],
                r["controller"]["median_ms"],
                r["controller"]["p95_ms"],
                r["controller_cpu"]["median_ms"],
                r["controller"]["n"],
                r["per_agent_loop"]["median_ms"],
                r["per_agent_loop"]["p95_ms"],
                r["per_agent_loop_cpu"]["median_ms"],
                r["per_agent_loop"]["n"],
                r["speedup"],
                r["mean_speed_m_s"]["controller"],
                r["mean_speed_m_s"]["per_agent_loop"],
                "-" if target is None else f"<= {target} ms {ok}",
            ]
        )
    print_table(
        "One control step (PSO + repulsion), ms: the controller vs a per-agent Python loop",
        [
            "agents",
            "median",
            "p95",
            "cpu",
            "n",
            "loop median",
            "loop p95",
            "loop cpu",
            "n",
            "speedup",
            "|v|",
            "loop |v|",
            "target",
        ],
        rows,
    )
    print()
    print_table(
        "One step of every avoidance level, ms (median / p95)",
        ["agents", *CONTROLLERS],
        [
            [r["agents"]] + [f"{r[k]['median_ms']:.3g} / {r[k]['p95_ms']:.3g}" for k in CONTROLLERS]
            for r in results["levels"]
        ],
    )
    one, five, fifteen = results["load_avg_1_5_15"]
    print(f"load average during the run (1, 5, 15 min): {one:.2f} {five:.2f} {fifteen:.2f}")


def main(argv: list[str] | None = None) -> int:
    """Run the benchmark and print the table (or JSON)."""
    p = parser(__doc__.splitlines()[0])
    p.add_argument(
        "--sizes",
        type=int,
        nargs="+",
        default=[5, 100, 1000],
        help="fleet sizes (default 5 100 1000)",
    )
    p.add_argument(
        "--level-sizes",
        type=int,
        nargs="+",
        default=[5, 20, 100],
        help="fleet sizes of the avoidance-level table (default 5 20 100)",
    )
    args = p.parse_args(argv)
    results = {
        "control_step": bench(args.sizes),
        "levels": bench_levels(args.level_sizes),
        "load_avg_1_5_15": list(os.getloadavg()),
    }
    emit(args.json, results, _show)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
