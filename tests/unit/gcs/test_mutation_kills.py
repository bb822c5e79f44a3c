"""Cases that kill surviving mutants of the pure cores (docs/testing.md: mutation testing).

Each test pins one behaviour a mutant of allocation, control, energy, metrics or statistics
changed without any other unit test noticing; expected values are worked out by hand.
"""

from __future__ import annotations

import math
import time

import numpy as np
import pandas as pd
import pytest

from trisar_fleet.contract.energy import EnergyModel
from trisar_gcs.allocation import GaParams, ga
from trisar_gcs.allocation.ga import GaAllocator, evolve, fitness_function, swap_mutation
from trisar_gcs.allocation.ga_tour import GaTourAllocator
from trisar_gcs.allocation.params import CostParams
from trisar_gcs.allocation.problem import AllocationProblem
from trisar_gcs.allocation.registry import make_allocator
from trisar_gcs.allocation.tour import population_tour_cost
from trisar_gcs.control.config import ControlConfig, ControlInput
from trisar_gcs.control.geometry import BoxArrays
from trisar_gcs.control.params import AvoidanceParams, PsoParams
from trisar_gcs.episode.fleet import FleetSnapshot
from trisar_gcs.episode.metrics import MetricsAccumulator
from trisar_gcs.experiments import stats

# ---- energy model (trisar_fleet/contract/energy.py) -------------------------------------------


@pytest.mark.parametrize("name", ["p_hover_pct_s", "c_drag", "c_mass"])
@pytest.mark.parametrize("value", [math.inf, math.nan, -1e-9])
def test_energy_coefficients_must_be_finite_and_not_negative(name: str, value: float) -> None:
    with pytest.raises(ValueError, match=rf"^energy {name} = .* must be finite and >= 0$"):
        EnergyModel(**{name: value})


@pytest.mark.parametrize("name", ["p_hover_pct_s", "c_drag", "c_mass"])
def test_a_zero_energy_coefficient_is_allowed(name: str) -> None:
    model = EnergyModel(**{name: 0.0})
    assert getattr(model, name) == 0.0
    assert model.drain_pct(0.0, 0.0, 1.0) == (0.0 if name == "p_hover_pct_s" else 0.28)


# ---- episode metrics (trisar_gcs/episode/metrics.py) ------------------------------------------


def _snap(pos: list[list[float]], battery: list[float], alive: list[bool]) -> FleetSnapshot:
    p = np.array(pos, dtype=float)
    zeros = np.zeros_like(p)
    return FleetSnapshot(0.0, p, zeros, zeros.copy(), np.array(battery), np.array(alive))


def test_the_step_a_vehicle_is_lost_counts_in_its_path_later_steps_do_not() -> None:
    acc = MetricsAccumulator(
        ("A", "B"),
        _snap([[0, 0, 0], [9, 0, 0]], [100, 100], [True] * 2),
        BoxArrays.from_corners([]),
        2.5,
    )
    acc.update(_snap([[3, 0, 0], [9, 4, 0]], [99, 98], [True, False]))  # B lost after 4 m
    acc.update(_snap([[3, 0, 0], [9, 4, 0]], [98, 98], [True, False]))  # B stays where lost
    acc.update(_snap([[3, 0, 0], [9, 4, 0]], [97, 98], [True, False]))
    m = acc.result()
    assert m.vehicles["B"].path_length_m == 4.0 and m.vehicles["A"].path_length_m == 3.0
    assert m.path_length_m == 7.0
    assert (m.vehicles["A"].alive, m.vehicles["B"].alive) == (True, False)
    assert (m.vehicles["A"].energy_pct, m.vehicles["B"].energy_pct) == (3.0, 2.0)
    assert m.vehicles["B"].final_battery_pct == 98.0


def test_without_obstacles_nothing_counts_as_an_obstacle_violation() -> None:
    start = _snap([[0, 0, 0], [50, 0, 0]], [100, 100], [True, True])
    acc = MetricsAccumulator(("A", "B"), start, BoxArrays.from_corners([]), 2.5)
    assert acc.update(start).drone_obstacle == 0
    assert acc.result().violations.drone_obstacle == 0 and not acc.result().had_violation


# ---- statistics (trisar_gcs/experiments/stats.py): the undefined cases and their notes ---------


def _all_nan(*values: float) -> bool:
    return all(isinstance(v, float) and math.isnan(v) for v in values)


def test_describe_of_nothing_one_and_two_values() -> None:
    empty = stats.describe([])
    assert empty.n == 0 and _all_nan(empty.mean, empty.sd, empty.minimum, empty.maximum)
    one = stats.describe([2.0])
    assert (one.n, one.mean, one.minimum, one.maximum) == (1, 2.0, 2.0, 2.0)
    assert _all_nan(one.sd)
    assert stats.describe([1.0, 3.0]).sd == pytest.approx(math.sqrt(2.0))


@pytest.mark.parametrize(("a", "b"), [([1.0], [2.0, 3.0, 4.0]), ([1.0, 2.0, 3.0], [4.0])])
def test_welch_with_a_single_episode_gives_the_difference_only(
    a: list[float], b: list[float]
) -> None:
    r = stats.welch(a, b)
    assert r.mean_diff == pytest.approx(np.mean(a) - np.mean(b))
    assert _all_nan(r.ci_low, r.ci_high, r.t, r.df, r.p, r.hedges_g)
    assert r.note == "fewer than 2 episodes in a group"


def test_welch_with_two_episodes_each_and_equal_variances_is_defined() -> None:
    r = stats.welch([1.0, 3.0], [5.0, 7.0])  # var 2 in each: se = sqrt(2), df = 2
    assert (r.mean_diff, r.t, r.df) == pytest.approx((-4.0, -4.0 / math.sqrt(2.0), 2.0))
    assert r.note == "" and r.ci_low < -4.0 < r.ci_high
    j = 1.0 - 3.0 / (4.0 * 4 - 9.0)
    assert r.hedges_g == pytest.approx(j * -4.0 / math.sqrt(2.0))


def test_hedges_g_with_a_pooled_variance_under_one() -> None:
    r = stats.welch([1.0, 1.2], [2.0, 2.2])  # pooled variance 0.02
    assert r.hedges_g == pytest.approx((1.0 - 3.0 / 7.0) * -1.0 / math.sqrt(0.02))


def test_welch_with_no_variance_keeps_the_difference_and_says_why() -> None:
    r = stats.welch([2.0, 2.0], [3.0, 3.0, 3.0])
    assert r.mean_diff == -1.0 and _all_nan(r.ci_low, r.ci_high, r.t, r.df, r.p, r.hedges_g)
    assert r.note == "zero variance in both groups"


def test_welch_confidence_sets_the_interval_width() -> None:
    a, b = [1.0, 2.0, 4.0, 7.0], [3.0, 5.0, 6.0, 9.0]
    wide, narrow = stats.welch(a, b, 0.99), stats.welch(a, b, 0.5)
    assert wide.ci_high - wide.ci_low > 2 * (narrow.ci_high - narrow.ci_low)


@pytest.mark.parametrize(("a", "b"), [([], [1.0]), ([1.0], []), ([], [])])
def test_mann_whitney_with_an_empty_group_is_undefined(a: list[float], b: list[float]) -> None:
    r = stats.mann_whitney(a, b)
    assert _all_nan(r.u, r.p, r.r) and r.note == "an empty group"


def test_mann_whitney_with_single_episodes_is_defined() -> None:
    r = stats.mann_whitney([1.0], [2.0, 3.0])
    assert (r.u, r.r, r.note) == (0.0, -1.0, "") and 0.0 < r.p <= 1.0
    assert stats.mann_whitney([5.0, 6.0], [2.0]).r == 1.0


def test_mann_whitney_of_all_equal_values() -> None:
    r = stats.mann_whitney([2.0, 2.0], [2.0])
    assert (r.u, r.r, r.note) == (1.0, 0.0, "every value is the same in both groups")
    assert _all_nan(r.p)


def test_fisher_with_an_empty_group_and_with_one_episode() -> None:
    empty = stats.fisher(0, 0, 1, 2)
    assert empty.table == ((0, 0), (1, 1)) and _all_nan(empty.odds_ratio, empty.p)
    one = stats.fisher(1, 1, 0, 1)
    assert one.table == ((1, 0), (0, 1)) and one.p == pytest.approx(1.0)
    assert one.odds_ratio == math.inf


def _frame(values: dict[tuple[str, str], list[float]]) -> pd.DataFrame:
    rows = [{"allocator": a, "repulsion": r, "y": v} for (a, r), vs in values.items() for v in vs]
    return pd.DataFrame(rows)


CELLS = (("ga", "on"), ("ga", "off"), ("greedy", "on"), ("greedy", "off"))
TOO_SMALL = "needs every cell and > 4 episodes"


@pytest.mark.parametrize(
    "values",
    [
        {c: [float(i)] for i, c in enumerate(CELLS)},  # 4 episodes: one per cell
        {c: [1.0, 2.0] for c in CELLS[:3]},  # 6 episodes, a cell missing
    ],
    ids=["four episodes", "missing cell"],
)
def test_the_models_refuse_too_little_data(values: dict[tuple[str, str], list[float]]) -> None:
    ols = stats.ols_interaction(_frame(values), "y")
    count = stats.count_interaction(_frame(values), "y")
    for result, model in ((ols, "OLS"), (count, "Poisson GLM")):
        assert (result.model, result.note) == (model, TOO_SMALL)
        assert _all_nan(result.estimate, result.ci_low, result.ci_high, result.p, result.p_robust)


def test_five_episodes_are_enough_for_the_count_model() -> None:
    values = {c: [float(i + 1)] for i, c in enumerate(CELLS)}
    values["ga", "on"] = [1.0, 3.0]
    count = stats.count_interaction(_frame(values), "y")
    assert count.model == "Poisson GLM" and count.note == ""
    # Saturated: each cell's fitted rate is its mean, so the estimate is the log-ratio contrast.
    assert count.estimate == pytest.approx(math.log(2.0 / 3.0) - math.log(2.0 / 4.0), rel=1e-6)


def test_ols_with_two_episodes_per_cell_is_defined() -> None:
    values = {c: [float(i), float(i) + 1.0] for i, c in enumerate(CELLS, start=1)}
    ols = stats.ols_interaction(_frame(values), "y")
    assert ols.model == "OLS" and ols.note == "" and math.isfinite(ols.p_robust)
    assert ols.estimate == pytest.approx((1.0 - 3.0) - (2.0 - 4.0)) and ols.ci_low < 0 < ols.ci_high


def test_ols_without_residual_variance_gives_the_estimate_only() -> None:
    values = {c: [float(i), float(i)] for i, c in enumerate(CELLS, start=1)}
    r = stats.ols_interaction(_frame(values), "y")
    assert (r.model, r.note) == ("OLS", "zero residual variance")
    assert r.estimate == pytest.approx((1.0 - 3.0) - (2.0 - 4.0))
    assert _all_nan(r.ci_low, r.ci_high, r.p, r.p_robust)


def test_counts_that_are_all_zero_are_not_modelled() -> None:
    r = stats.count_interaction(_frame({c: [0.0, 0.0] for c in CELLS}), "y")
    assert r.model == "Poisson GLM"
    assert r.note == "no violation-step in any episode: nothing to model"
    assert _all_nan(r.estimate, r.ci_low, r.ci_high, r.p, r.p_robust)


def test_a_zero_cell_gets_pseudo_counts_in_every_cell() -> None:
    values = {("ga", "on"): [0.0, 0.0], ("ga", "off"): [2.0, 4.0]}
    values |= {("greedy", "on"): [3.0, 5.0], ("greedy", "off"): [1.0, 3.0]}
    r = stats.count_interaction(_frame(values), "y")
    assert r.note.startswith("quasi-separation: zero counts in every episode of ga/on; fitted")
    # With 0.5 added to each cell as one more episode, the Poisson MLE of each cell is its mean.
    means = {c: (sum(v) + 0.5) / (len(v) + 1) for c, v in values.items()}
    expected = math.log(means["ga", "on"] / means["greedy", "on"]) - math.log(
        means["ga", "off"] / means["greedy", "off"]
    )
    assert r.estimate == pytest.approx(expected, rel=1e-6)


# ---- GA (trisar_gcs/allocation/ga.py) ---------------------------------------------------------


def test_two_tasks_are_searched_not_taken_in_index_order() -> None:
    # Both tasks are cheaper for agent 1 and capacity sends the second-decoded task to agent 0,
    # so flying order [1, 0] costs 11.82 and [0, 1] 13.91 (the paper's decode: c(a, t) summed).
    costs = np.array(
        [[8.245026313708422, 8.271467107628443], [5.637930049379278, 3.5722124207932744]]
    )
    both = fitness_function(costs, 500.0)(np.array([[0, 1], [1, 0]]))
    assert both[1] < both[0]
    order, generations = evolve(costs, GaParams(), 500.0, np.random.default_rng(0))
    assert order.tolist() == [1, 0] and generations > 0


def test_a_single_task_runs_no_generation() -> None:
    order, generations = evolve(np.ones((2, 1)), GaParams(), 500.0, np.random.default_rng(0))
    assert (order.tolist(), generations) == ([0], 0)


def test_a_flat_landscape_stops_after_exactly_the_stall_generations() -> None:
    # Every order costs the same, so no generation improves and the stall count alone ends it.
    for stall in (1, 5):
        params = GaParams(stall_generations=stall)
        assert evolve(np.ones((2, 4)), params, 500.0, np.random.default_rng(0))[1] == stall


@pytest.mark.parametrize(
    ("field", "value", "message"),
    [
        ("population", 1, "population = 1 must be >= 2"),
        ("elites", -1, r"elites = -1 must be in \[0, population\)"),
        ("elites", 40, r"elites = 40 must be in \[0, population\)"),
        ("tournament", 0, r"tournament = 0 must be in \[1, population\]"),
        ("tournament", 41, r"tournament = 41 must be in \[1, population\]"),
        ("max_generations", -1, "max_generations must be >= 0 and stall_generations >= 1"),
        ("stall_generations", 0, "max_generations must be >= 0 and stall_generations >= 1"),
        ("crossover_prob", -0.1, r"crossover_prob = -0.1 must be in \[0, 1\]"),
        ("mutation_prob", 1.5, r"mutation_prob = 1.5 must be in \[0, 1\]"),
    ],
)
def test_ga_parameters_out_of_range_are_refused_by_name(
    field: str, value: float, message: str
) -> None:
    with pytest.raises(ValueError, match=f"^{message}$"):
        GaParams(**{field: value})


@pytest.mark.parametrize(
    "fields",
    [
        {"population": 2, "elites": 0, "tournament": 1, "max_generations": 0},
        {"population": 2, "elites": 1, "tournament": 2, "stall_generations": 1},
        {"crossover_prob": 0.0, "mutation_prob": 1.0},
        {"crossover_prob": 1.0, "mutation_prob": 0.0},
    ],
)
def test_ga_parameters_at_their_bounds_are_accepted(fields: dict[str, float]) -> None:
    params = GaParams(**fields)
    assert all(getattr(params, name) == value for name, value in fields.items())


def test_ga_tour_runs_the_parameters_it_is_given() -> None:
    p = AllocationProblem(
        ("a0", "a1"),
        np.array([[0.0, 0, 0], [100.0, 0, 0]]),
        np.array([100.0, 50.0]),
        ("t0", "t1", "t2"),
        np.array([[30.0, 0, 0], [60.0, 0, 0], [80.0, 0, 0]]),
        np.array([1.0, 6.0, 10.0]),
        np.array([1.0, 1.25, 1.0]),
        10.0,
        CostParams(),
    )
    rng = np.random.default_rng(0)
    assert GaTourAllocator(GaParams(max_generations=0)).allocate(p, rng).generations == 0
    assert GaTourAllocator(GaParams(max_generations=3)).allocate(p, rng).generations == 3


# ---- Control parameters (trisar_gcs/control/params.py, config.py) ----------------------------


@pytest.mark.parametrize(
    ("cls", "fields", "message"),
    [
        (PsoParams, {"particles": 0}, "particles must be >= 1 and iterations >= 0"),
        (PsoParams, {"iterations": -1}, "particles must be >= 1 and iterations >= 0"),
        (PsoParams, {"noise_std_m_s": -0.1}, "noise_std_m_s and collision_penalty must be >= 0"),
        (PsoParams, {"collision_penalty": -1.0}, "noise_std_m_s and collision_penalty must be"),
        (AvoidanceParams, {"d_safe_m": 0.0}, "d_safe_m must be > 0 and k_rep_m_s >= 0"),
        (AvoidanceParams, {"k_rep_m_s": -0.1}, "d_safe_m must be > 0 and k_rep_m_s >= 0"),
        (ControlConfig, {"v_max_m_s": 0.0, "dt_s": 0.1}, "v_max_m_s = 0.0 and dt_s = 0.1 must"),
        (ControlConfig, {"v_max_m_s": 5.0, "dt_s": 0.0}, "v_max_m_s = 5.0 and dt_s = 0.0 must"),
    ],
)
def test_control_parameters_out_of_range_are_refused(
    cls: type, fields: dict[str, float], message: str
) -> None:
    with pytest.raises(ValueError, match=f"^{message}"):
        cls(**fields)


def test_control_parameters_at_their_bounds_are_accepted() -> None:
    pso = PsoParams(particles=1, iterations=0, noise_std_m_s=0.0, collision_penalty=0.0)
    assert (pso.particles, pso.iterations) == (1, 0)
    assert AvoidanceParams(d_safe_m=1e-9, k_rep_m_s=0.0).k_rep_m_s == 0.0
    assert ControlConfig(v_max_m_s=1e-9, dt_s=1e-9).dt_s == 1e-9


@pytest.mark.parametrize(
    ("shapes", "message"),
    [
        (((2, 3), (1, 3), (2, 3), (2,)), "positions, velocities and targets must all be"),
        (((2, 3), (2, 3), (2, 2), (2,)), "positions, velocities and targets must all be"),
        (((2, 2), (2, 2), (2, 2), (2,)), "positions, velocities and targets must all be"),
        (((2, 3), (2, 3), (2, 3), (3,)), r"has_target must be \(N,\)"),
    ],
)
def test_control_input_shapes_are_checked(
    shapes: tuple[tuple[int, ...], ...], message: str
) -> None:
    pos, vel, target, has = shapes
    with pytest.raises(ValueError, match=message):
        ControlInput(np.zeros(pos), np.zeros(vel), np.zeros(target), np.zeros(has, dtype=bool))
    ok = ControlInput(np.zeros((2, 3)), np.zeros((2, 3)), np.zeros((2, 3)), np.ones(2, bool))
    assert ok.count == 2


@pytest.mark.parametrize(
    ("fields", "message"),
    [
        ({"rooftop_factor": 0.0}, "type factors must be > 0"),
        ({"ground_factor": 0.0}, "type factors must be > 0"),
        ({"ground_factor": -1.0}, "type factors must be > 0"),
        ({"unassigned_penalty": -1.0}, "unassigned_penalty = -1.0 must be >= 0"),
    ],
)
def test_cost_parameters_out_of_range_are_refused(fields: dict[str, float], message: str) -> None:
    with pytest.raises(ValueError, match=f"^{message}$"):
        CostParams(**fields)


def test_cost_parameters_at_their_bounds_are_accepted() -> None:
    params = CostParams(rooftop_factor=1e-9, ground_factor=1e-9, unassigned_penalty=0.0)
    assert params.unassigned_penalty == 0.0


# ---- ga-tour and the auction at their edges (allocation/ga_tour.py, auction.py) ---------------


def _line_problem(n_agents: int) -> AllocationProblem:
    """Agents at x = 0, 100, ...; three tasks on the x axis; unit factors."""
    return AllocationProblem(
        tuple(f"a{i}" for i in range(n_agents)),
        np.array([[100.0 * i, 0, 0] for i in range(n_agents)]).reshape(n_agents, 3),
        np.full(n_agents, 100.0),
        ("t0", "t1", "t2"),
        np.array([[30.0, 0, 0], [60.0, 0, 0], [80.0, 0, 0]]),
        np.array([1.0, 1.0, 1.0]),
        np.array([1.0, 1.0, 1.0]),
        10.0,
        CostParams(),
    )


def test_ga_tour_without_agents_leaves_every_task_at_its_penalty() -> None:
    p = _line_problem(0)
    got = GaTourAllocator(GaParams(max_generations=2)).allocate(p, np.random.default_rng(0))
    assert got.assignment == {}
    assert got.cost == pytest.approx(3 * p.cost.unassigned_penalty)


def test_ga_tour_made_without_parameters_runs_the_papers() -> None:
    assert GaTourAllocator().params == GaParams()


def test_the_auction_gives_a_lone_agent_every_task_nearest_first() -> None:
    got = make_allocator("auction").allocate(_line_problem(1), np.random.default_rng(0))
    assert got.assignment == {"a0": ("t0", "t1", "t2")}


def test_tour_fitness_without_agents_is_every_penalty() -> None:
    p = _line_problem(0)
    orders = np.array([[0, 1, 2], [2, 0, 1]])
    none = np.full((2, 3), -1)
    got = population_tour_cost(p, orders, none)
    assert got.tolist() == [3 * p.cost.unassigned_penalty] * 2


def test_an_allocation_is_timed_from_its_start() -> None:
    before = time.perf_counter_ns()
    got = make_allocator("auction").allocate(_line_problem(2), np.random.default_rng(0))
    elapsed_ms = (time.perf_counter_ns() - before) / 1e6
    assert 0.0 < got.time_ms <= elapsed_ms


@pytest.mark.parametrize(
    ("base", "step", "improves"),
    [(1.0, 1.5e-12, True), (1.0, 0.9e-12, False), (1000.0, 1.5e-9, True), (1000.0, 9e-10, False)],
)
def test_the_ga_counts_only_improvements_beyond_its_relative_tolerance(
    base: float, step: float, improves: bool
) -> None:
    """Each generation's children beat the last by `step`: past 1e-12 * max(1, |best|) the GA
    runs every generation; below it the one-generation stall ends the run at once."""
    state = {"best": base, "calls": 0}

    def evaluate(orders: np.ndarray) -> np.ndarray:
        if state["calls"]:
            state["best"] -= step
        state["calls"] += 1
        return np.full(len(orders), state["best"])

    params = GaParams(population=8, max_generations=10, stall_generations=1)
    _, generations = evolve(np.ones((2, 4)), params, 0.0, np.random.default_rng(0), evaluate)
    assert generations == (10 if improves else 1)


def test_ga_crossover_makes_orders_the_first_population_did_not_have() -> None:
    """Without mutation, only crossing two different parents makes a new order."""
    seen: list[set[tuple[int, ...]]] = []

    def evaluate(orders: np.ndarray) -> np.ndarray:
        seen.append({tuple(o) for o in orders.tolist()})
        return np.arange(len(orders), dtype=float)

    params = GaParams(
        population=10, max_generations=3, stall_generations=5, crossover_prob=1.0, mutation_prob=0.0
    )
    evolve(np.ones((2, 6)), params, 0.0, np.random.default_rng(3), evaluate)
    assert set().union(*seen[1:]) - seen[0]


def test_swap_mutation_swaps_two_gene_orders() -> None:
    population = np.tile(np.arange(2), (40, 1))
    swap_mutation(population, 0.5, np.random.default_rng(0))  # one hit in a row: swapped
    assert (population[:, 0] == 1).any() and sorted(population[0].tolist()) == [0, 1]


def test_the_ga_without_agents_leaves_every_task_at_its_penalty() -> None:
    p = _line_problem(0)
    got = GaAllocator(GaParams(max_generations=2)).allocate(p, np.random.default_rng(0))
    assert got.assignment == {} and got.cost == pytest.approx(3 * p.cost.unassigned_penalty)
    assert GaAllocator().params == GaParams()
    three = GaAllocator(GaParams(max_generations=3, stall_generations=5))
    assert three.allocate(_line_problem(2), np.random.default_rng(0)).generations == 3


def test_an_allocation_problem_names_what_is_wrong() -> None:
    good = _line_problem(2)

    def with_(**change: object) -> AllocationProblem:
        fields = {f: getattr(good, f) for f in good.__dataclass_fields__}
        return AllocationProblem(**{**fields, **change})

    with pytest.raises(ValueError, match=r"^battery_pct has shape \(3,\), expected \(2,\)$"):
        with_(battery_pct=np.ones(3))
    for name, shape in [("agent_pos_enu_m", "(2, 3)"), ("task_pos_enu_m", "(3, 3)")]:
        with pytest.raises(
            ValueError, match=rf"^{name} has shape \(2, 2\), expected \{shape[:-1]}\)$"
        ):
            with_(**{name: np.zeros((2, 2))})
    with pytest.raises(ValueError, match=r"^type_factor has shape \(2,\), expected \(3,\)$"):
        with_(type_factor=np.ones(2))
    with pytest.raises(ValueError, match=r"^urgency is not finite$"):
        with_(urgency=np.array([1.0, math.nan, 1.0]))
    with pytest.raises(ValueError, match=r"^battery_pct = \[ 50.  100.1\] is outside \[0, 100\]$"):
        with_(battery_pct=np.array([50.0, 100.1]))
    with pytest.raises(ValueError, match=r"^battery_pct = .* is outside \[0, 100\]$"):
        with_(battery_pct=np.array([-0.1, 50.0]))
    with pytest.raises(ValueError, match=r"^v_max_m_s = 0.0 must be > 0$"):
        with_(v_max_m_s=0.0)
    assert with_(battery_pct=np.array([0.0, 100.0])).n_agents == 2  # both bounds are allowed
    assert with_(v_max_m_s=0.5).v_max_m_s == 0.5


@pytest.mark.parametrize("prob", [1.0, 0.5])
def test_pmx_cut_points_follow_deaps_rule(prob: float, monkeypatch: pytest.MonkeyPatch) -> None:
    """The segments crossed are DEAP's cxPartialyMatched ones: c1 uniform on 0..T, c2 on
    0..T-1, bumped past c1 when c2 >= c1, segment [min, max); a pair crosses w.p. prob."""
    n_genes, n_pairs = 5, 4000
    masks: list[np.ndarray] = []
    monkeypatch.setattr(ga, "_pmx_children", lambda keep, give, seg: masks.append(seg) or keep)
    keep = np.tile(np.arange(n_genes), (2 * n_pairs, 1))
    ga._pmx_stacked(keep, keep, prob, np.random.default_rng(11))
    drawn = [(int(m.argmax()), int(m.sum())) if m.any() else None for m in masks[0][:n_pairs]]
    crossed = [d for d in drawn if d is not None]
    expected: dict[tuple[int, int], float] = {}
    for c1 in range(n_genes + 1):
        for c2 in range(n_genes):
            lo, hi = sorted((c1, c2 + 1 if c2 >= c1 else c2))
            if hi > lo:
                key = (lo, hi - lo)
                expected[key] = expected.get(key, 0.0) + 1.0 / ((n_genes + 1) * n_genes)
    share = sum(expected.values())  # draws giving a non-empty segment
    assert len(crossed) / n_pairs == pytest.approx(prob * share, abs=0.03)
    for key, p in expected.items():
        assert crossed.count(key) / len(crossed) == pytest.approx(p / share, abs=0.02), key
