"""`trisar allocate`: one task allocation of a mission's search agents, as JSON or a table.

The search agents stand at their spawn positions with full batteries; the targets carry the
seed's ground-target jitter. The generator is drawn exactly as an episode draws it (jitter first,
then the allocator), so `--seed N` shows the allocation episode N starts with.
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path
from typing import Any

from trisar_fleet.contract import argtypes


def add_parser(sub: argparse._SubParsersAction) -> None:
    """Register the subcommand."""
    from trisar_gcs.allocation.registry import ALLOCATORS

    parser = sub.add_parser(
        "allocate",
        help="allocate a mission's targets to its search agents (GA or greedy)",
        description=__doc__,
        epilog="example: trisar allocate --allocator ga --seed 7 --json",
    )
    parser.add_argument(
        "--scenario",
        type=Path,
        default=None,
        metavar="FILE",
        help="mission file (default: the shipped metropolis.toml)",
    )
    parser.add_argument(
        "--allocator",
        choices=sorted(ALLOCATORS),
        default="ga",
        help="; ".join(f"{a.name}: {a.help}" for a in ALLOCATORS.values())
        + " (default %(default)s)",
    )
    parser.add_argument(
        "--seed",
        type=argtypes.seed,
        default=0,
        help="seed of the jitter and the GA (default %(default)s)",
    )
    parser.add_argument("--json", action="store_true", help="print one JSON object")
    parser.set_defaults(run=run)


def run(args: argparse.Namespace) -> int:
    """Load the scenario, allocate once, print the result."""
    import numpy as np

    from trisar_gcs.allocation import make_allocator
    from trisar_gcs.mission.problem import allocation_problem
    from trisar_gcs.mission.scenario import default_scenario_path, load_scenario

    scenario = load_scenario(args.scenario or default_scenario_path())
    rng = np.random.default_rng(args.seed)
    targets = scenario.jittered_targets(rng)
    problem = allocation_problem(scenario, targets)
    allocation = make_allocator(args.allocator, scenario.ga).allocate(problem, rng)
    types = {t.target_id: t.target_type.value for t in targets}
    result: dict[str, Any] = {
        "scenario": scenario.path,
        "scenario_sha256": scenario.sha256,
        "seed": args.seed,
        "allocator": allocation.allocator,
        "agents": [
            {"id": agent_id, "position": pos.tolist(), "battery": float(battery)}
            for agent_id, pos, battery in zip(
                problem.agent_ids, problem.agent_pos_enu_m, problem.battery_pct, strict=True
            )
        ],
        "tasks": [
            {
                "id": task_id,
                "position": pos.tolist(),
                "type": types[task_id],
                "urgency": float(urgency),
            }
            for task_id, pos, urgency in zip(
                problem.task_ids, problem.task_pos_enu_m, problem.urgency, strict=True
            )
        ],
        "v_max": problem.v_max_m_s,
        "assignment": {a: list(tasks) for a, tasks in allocation.assignment.items()},
        "cost": allocation.cost,
        "generations": allocation.generations,
        "time_ms": allocation.time_ms,
    }
    print(json.dumps(result, indent=2) if args.json else _table(result))
    return 0


def _table(r: dict[str, Any]) -> str:
    """Return the result as a readable text table."""
    lines = [
        f"scenario {r['scenario']}  seed {r['seed']}  allocator {r['allocator']}  "
        f"v_max {r['v_max']:g} m/s",
        "",
        f"{'agent':<8} {'x':>8} {'y':>8} {'z':>8} {'battery':>8}  queue",
    ]
    for a in r["agents"]:
        x, y, z = a["position"]
        queue = " -> ".join(r["assignment"][a["id"]]) or "(idle)"
        lines.append(f"{a['id']:<8} {x:8.2f} {y:8.2f} {z:8.2f} {a['battery']:7.1f}%  {queue}")
    lines += ["", f"{'task':<8} {'x':>8} {'y':>8} {'z':>8} {'type':>8} {'urgency':>8}"]
    for t in r["tasks"]:
        x, y, z = t["position"]
        lines.append(f"{t['id']:<8} {x:8.2f} {y:8.2f} {z:8.2f} {t['type']:>8} {t['urgency']:8g}")
    lines += [
        "",
        f"cost {r['cost']:.6f}  generations {r['generations']}  time {r['time_ms']:.3f} ms",
    ]
    return "\n".join(lines)
