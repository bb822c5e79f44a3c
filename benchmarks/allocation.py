"""Allocation: GA time beside DEAP, quality against brute force, every allocator by size.

(1) Time: the project's GA, the same GA written with DEAP (selTournament 3, cxPartialyMatched 0.85,
mutShuffleIndexes 0.15 on every child, elitism 2, population 40, <= 100 generations, stop after 15
stale) and the greedy baseline, on the default scenario with each seed's jitter; median and p95
over the seeds, mean costs. Targets: GA median <= 5 ms, >= 10x faster than DEAP at equal or lower
mean cost.
(2) Quality: share of random 3-agent x 8-task instances where the GA's cost equals the optimum of
the decoder over all 8! orders (target >= 95 %), with DEAP's and greedy's shares beside it.
(3) Sizes: every registered allocator (greedy, the baseline, in the same run) on random
instances of 3 x 8, 10 x 30 and 30 x 100 agents x tasks: median and p95 wall time, and the mean
tour cost (travel between tasks counted) and paper cost (each task from the agent's start) of
its queues, so the allocators are compared on one objective each.

    python -m benchmarks.allocation [--seeds 200] [--instances 200] [--sizes-reps 10] [--json]
"""

from __future__ import annotations

import random
from typing import Any

import numpy as np

from benchmarks._common import emit, parser, print_table, stats_ms, time_ns
from trisar_gcs.allocation import AllocationProblem, CostParams, GaParams, cost_matrix
from trisar_gcs.allocation.exhaustive import all_orders, optimum
from trisar_gcs.allocation.ga import GaAllocator
from trisar_gcs.allocation.greedy import GreedyAllocator
from trisar_gcs.allocation.registry import ALLOCATORS, make_allocator
from trisar_gcs.allocation.tour import tour_cost
from trisar_gcs.mission.problem import allocation_problem
from trisar_gcs.mission.scenario import Scenario, default_scenario_path, load_scenario

WARMUP = 10
EQUAL_REL_TOL = 1e-9
AREA_HALF_M = 100.0
ALT_MAX_M = 40.0
BATTERY_MIN_PCT = 20.0
N_AGENTS, N_TASKS = 3, 8
SIZES = ((3, 8), (10, 30), (30, 100))


def _decode_python(costs: list[list[float]], order: list[int], penalty: float) -> float:
    """The round-based decode written plainly, as a DEAP user would: fitness of one order."""
    n_agents = len(costs)
    if n_agents == 0:
        return penalty * len(order)
    total, used = 0.0, set()
    for task in order:
        if len(used) == n_agents:
            used = set()
        agent = min((a for a in range(n_agents) if a not in used), key=lambda a: costs[a][task])
        used.add(agent)
        total += costs[agent][task]
    return total


class DeapGa:
    """The paper's GA with DEAP's operators and the same parameters and stopping rule."""

    def __init__(self, params: GaParams) -> None:
        from deap import base, creator, tools

        if not hasattr(creator, "TrisarFitness"):
            creator.create("TrisarFitness", base.Fitness, weights=(-1.0,))
            creator.create("TrisarIndividual", list, fitness=creator.TrisarFitness)
        self.params = params
        self.creator = creator
        self.tools = tools
        self.toolbox = base.Toolbox()
        self.toolbox.register("mate", tools.cxPartialyMatched)
        self.toolbox.register("mutate", tools.mutShuffleIndexes, indpb=params.mutation_prob)
        self.toolbox.register("select", tools.selTournament, tournsize=params.tournament)

    def allocate(self, problem: AllocationProblem, seed: int) -> tuple[float, int]:
        """Return (cost of the best order, generations run), seeded through Python's random."""
        random.seed(seed)
        p, tb = self.params, self.toolbox
        costs = cost_matrix(problem).tolist()
        penalty = problem.cost.unassigned_penalty
        n = problem.n_tasks
        population = [
            self.creator.TrisarIndividual(random.sample(range(n), n)) for _ in range(p.population)
        ]
        for ind in population:
            ind.fitness.values = (_decode_python(costs, ind, penalty),)
        best = min(ind.fitness.values[0] for ind in population)
        generations = stale = 0
        while generations < p.max_generations and stale < p.stall_generations:
            elites = [tb.clone(ind) for ind in self.tools.selBest(population, p.elites)]
            children = [tb.clone(ind) for ind in tb.select(population, p.population - p.elites)]
            for a, b in zip(children[::2], children[1::2], strict=False):
                if random.random() < p.crossover_prob:
                    tb.mate(a, b)
            for child in children:
                tb.mutate(child)
                child.fitness.values = (_decode_python(costs, child, penalty),)
            population = elites + children
            generations += 1
            new_best = min(ind.fitness.values[0] for ind in population)
            if best - new_best > 1e-12 * max(1.0, abs(best)):
                best, stale = new_best, 0
            else:
                stale += 1
        return best, generations


def _metropolis_problem(s: Scenario, seed: int) -> tuple[AllocationProblem, np.random.Generator]:
    rng = np.random.default_rng(seed)
    return allocation_problem(s, s.jittered_targets(rng)), rng


def bench_time(s: Scenario, n_seeds: int) -> dict[str, Any]:
    """Time the GA, DEAP's GA and greedy on the metropolis over seeds 0..n_seeds-1."""
    ga, greedy, deap_ga = GaAllocator(s.ga), GreedyAllocator(), DeapGa(s.ga)
    for seed in range(WARMUP):
        problem, rng = _metropolis_problem(s, 10_000 + seed)
        ga.allocate(problem, rng)
        deap_ga.allocate(problem, seed)
    rows: dict[str, dict[str, list]] = {
        k: {"ns": [], "cost": [], "gens": []} for k in ("ga", "deap", "greedy")
    }
    for seed in range(n_seeds):
        problem, rng = _metropolis_problem(s, seed)
        runs = {
            "ga": lambda p=problem, r=rng: _cost_gens(ga.allocate(p, r)),
            "deap": lambda p=problem, sd=seed: deap_ga.allocate(p, sd),
            "greedy": lambda p=problem, r=rng: _cost_gens(greedy.allocate(p, r)),
        }
        for name, fn in runs.items():
            ns, (cost, gens) = time_ns(fn)  # type: ignore[misc]
            rows[name]["ns"].append(ns)
            rows[name]["cost"].append(cost)
            rows[name]["gens"].append(gens)
    out = {
        name: {
            **stats_ms(r["ns"]),
            "mean_cost": float(np.mean(r["cost"])),
            "mean_generations": float(np.mean(r["gens"])),
        }
        for name, r in rows.items()
    }
    out["speedup_median_vs_deap"] = out["deap"]["median_ms"] / out["ga"]["median_ms"]
    return out


def _cost_gens(allocation: Any) -> tuple[float, int]:
    return allocation.cost, allocation.generations


def random_instance(
    rng: np.random.Generator, n_agents: int = N_AGENTS, n_tasks: int = N_TASKS
) -> AllocationProblem:
    """Return a random instance (3 x 8 by default): positions, batteries, urgencies, types."""

    def positions(n: int) -> np.ndarray:
        xy = rng.uniform(-AREA_HALF_M, AREA_HALF_M, size=(n, 2))
        return np.column_stack([xy, rng.uniform(0.0, ALT_MAX_M, size=n)])

    cost = CostParams()
    return AllocationProblem(
        agent_ids=tuple(f"A{i}" for i in range(n_agents)),
        agent_pos_enu_m=positions(n_agents),
        battery_pct=rng.uniform(BATTERY_MIN_PCT, 100.0, size=n_agents),
        task_ids=tuple(f"T{i}" for i in range(n_tasks)),
        task_pos_enu_m=positions(n_tasks),
        urgency=rng.uniform(1.0, 10.0, size=n_tasks),
        type_factor=np.where(rng.random(n_tasks) < 0.5, cost.rooftop_factor, cost.ground_factor),
        v_max_m_s=15.0,
        cost=cost,
    )


def bench_quality(params: GaParams, n_instances: int) -> dict[str, Any]:
    """Share of random instances where each allocator's cost equals the brute-force optimum."""
    orders = all_orders(N_TASKS)
    ga, greedy, deap_ga = GaAllocator(params), GreedyAllocator(), DeapGa(params)
    hits = {"ga": 0, "deap": 0, "greedy": 0}
    gaps = {"ga": [], "deap": [], "greedy": []}
    for k in range(n_instances):
        rng = np.random.default_rng(1_000_000 + k)
        problem = random_instance(rng)
        costs = cost_matrix(problem)
        _, best = optimum(costs, problem.cost.unassigned_penalty, orders)
        found = {
            "ga": ga.allocate(problem, rng).cost,
            "deap": deap_ga.allocate(problem, k)[0],
            "greedy": greedy.allocate(problem, rng).cost,
        }
        for name, cost in found.items():
            hits[name] += cost <= best * (1 + EQUAL_REL_TOL)
            gaps[name].append(cost / best - 1.0)
    return {
        name: {
            "optimal_share": hits[name] / n_instances,
            "mean_gap_pct": 100 * float(np.mean(gaps[name])),
            "max_gap_pct": 100 * float(np.max(gaps[name])),
        }
        for name in hits
    } | {"instances": n_instances, "orders_per_instance": int(orders.shape[0])}


def bench_sizes(params: GaParams, reps: int) -> dict[str, Any]:
    """Time every registered allocator and cost its queues, per instance size."""
    out: dict[str, Any] = {}
    for n_agents, n_tasks in SIZES:
        rows: dict[str, dict[str, list[float]]] = {}
        for name in ALLOCATORS:
            allocator = make_allocator(name, params)
            allocator.allocate(
                random_instance(np.random.default_rng(7), n_agents, n_tasks),
                rng=np.random.default_rng(0),
            )
            ns, tour, paper = [], [], []
            for k in range(reps):
                problem = random_instance(np.random.default_rng(2_000_000 + k), n_agents, n_tasks)
                took, allocation = time_ns(
                    lambda p=problem, a=allocator, k=k: a.allocate(p, np.random.default_rng(k))
                )
                index = {t: i for i, t in enumerate(problem.task_ids)}
                queues = [[index[t] for t in allocation.assignment[a]] for a in problem.agent_ids]  # type: ignore[attr-defined]
                ns.append(took)
                tour.append(tour_cost(problem, queues))
                costs = cost_matrix(problem)
                paper.append(sum(costs[a, t] for a, q in enumerate(queues) for t in q))
            rows[name] = {"ns": ns, "tour": tour, "paper": paper}
        out[f"{n_agents}x{n_tasks}"] = {
            name: {
                **stats_ms(r["ns"]),
                "mean_tour_cost": float(np.mean(r["tour"])),
                "mean_paper_cost": float(np.mean(r["paper"])),
            }
            for name, r in rows.items()
        }
    return out


def _show(r: dict[str, Any]) -> None:
    t = r["time"]
    print_table(
        f"GA allocation time, metropolis, {t['ga']['n']} seeds "
        f"(GA {t['speedup_median_vs_deap']:.1f}x faster than DEAP at the median)",
        ["allocator", "median ms", "p95 ms", "mean ms", "mean cost", "mean gens"],
        [
            [
                name,
                t[name]["median_ms"],
                t[name]["p95_ms"],
                t[name]["mean_ms"],
                t[name]["mean_cost"],
                t[name]["mean_generations"],
            ]
            for name in ("ga", "deap", "greedy")
        ],
    )
    q = r["quality"]
    print()
    print_table(
        f"Solution quality, {q['instances']} random {N_AGENTS}x{N_TASKS} instances "
        f"(optimum over all {q['orders_per_instance']} orders)",
        ["allocator", "optimal share", "mean gap %", "max gap %"],
        [
            [
                name,
                f"{100 * q[name]['optimal_share']:.1f} %",
                q[name]["mean_gap_pct"],
                q[name]["max_gap_pct"],
            ]
            for name in ("ga", "deap", "greedy")
        ],
    )
    for size, by_name in r["sizes"].items():
        print()
        reps = next(iter(by_name.values()))["n"]
        print_table(
            f"Every allocator, random {size} instances (agents x tasks), {reps} each",
            ["allocator", "median ms", "p95 ms", "mean tour cost", "mean paper cost"],
            [
                [name, v["median_ms"], v["p95_ms"], v["mean_tour_cost"], v["mean_paper_cost"]]
                for name, v in by_name.items()
            ],
        )


def main(argv: list[str] | None = None) -> int:
    """Run both benchmarks and print one table each (or JSON)."""
    p = parser(__doc__.splitlines()[0])
    p.add_argument("--seeds", type=int, default=200, help="metropolis seeds (default 200)")
    p.add_argument("--instances", type=int, default=200, help="random instances (default 200)")
    p.add_argument("--sizes-reps", type=int, default=10, help="instances per size (default 10)")
    args = p.parse_args(argv)
    s = load_scenario(default_scenario_path())
    results = {
        "time": bench_time(s, args.seeds),
        "quality": bench_quality(s.ga, args.instances),
        "sizes": bench_sizes(s.ga, args.sizes_reps),
    }
    emit(args.json, results, _show)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
