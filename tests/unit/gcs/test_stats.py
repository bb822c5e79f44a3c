"""The study's statistics against values computed independently: hand formulas, exact
enumeration, and the paper's own published table (its Welch rows follow from its means and sds)."""

from __future__ import annotations

import itertools
import math

import numpy as np
import pandas as pd
import pytest
from scipy import stats as sps

from trisar_gcs.experiments import paper_reference as paper
from trisar_gcs.experiments import stats

A = [12.0, 15.0, 11.0, 18.0, 14.0]
B = [10.0, 9.0, 13.0, 8.0, 11.0, 9.0]


def test_describe_matches_hand_values() -> None:
    d = stats.describe(A)
    assert d.n == 5 and d.mean == pytest.approx(14.0)
    # sum of squared deviations = 4 + 1 + 9 + 16 + 0 = 30, / (n - 1) = 7.5
    assert d.sd == pytest.approx(math.sqrt(7.5))
    assert (d.minimum, d.maximum) == (11.0, 18.0)
    assert math.isnan(stats.describe([]).mean) and math.isnan(stats.describe([3.0]).sd)


def test_welch_against_hand_formulas() -> None:
    # A: mean 14, var 7.5, n 5; B: mean 10, var 3.2, n 6 (deviations 0,-1,3,-2,1,-1 -> 16/5).
    va, vb = 7.5 / 5, 3.2 / 6
    se = math.sqrt(va + vb)
    df = (va + vb) ** 2 / (va**2 / 4 + vb**2 / 5)
    t = 4.0 / se
    w = stats.welch(A, B)
    assert w.mean_diff == pytest.approx(4.0)
    assert w.t == pytest.approx(t) and w.df == pytest.approx(df)
    assert w.p == pytest.approx(2 * sps.t.sf(t, df))
    half = sps.t.ppf(0.975, df) * se
    assert (w.ci_low, w.ci_high) == (pytest.approx(4 - half), pytest.approx(4 + half))
    pooled = math.sqrt((4 * 7.5 + 5 * 3.2) / 9)
    assert w.hedges_g == pytest.approx((1 - 3 / (4 * 11 - 9)) * 4.0 / pooled)
    # and scipy's own Welch agrees on t and p
    ref = sps.ttest_ind(A, B, equal_var=False)
    assert w.t == pytest.approx(ref.statistic) and w.p == pytest.approx(ref.pvalue)


@pytest.mark.parametrize(("metric", "repulsion"), sorted(paper.PAPER_WELCH))
def test_welch_from_stats_reproduces_the_papers_table(metric: str, repulsion: str) -> None:
    field = {"steps": "steps", "path_length_m": "path_m", "energy_pct": "energy_pct"}[metric]
    ga, greedy = ("Full", "No-GA") if repulsion == "on" else ("No-Repulsion", "Floor")
    a = getattr(paper.PAPER_TABLE[ga], field)
    b = getattr(paper.PAPER_TABLE[greedy], field)
    w = stats.welch_from_stats(
        stats.Describe(30, a.mean, a.sd, math.nan, math.nan),
        stats.Describe(30, b.mean, b.sd, math.nan, math.nan),
    )
    ref = paper.PAPER_WELCH[(metric, repulsion)]
    assert round(w.mean_diff, 2) == pytest.approx(ref.mean_diff)
    assert round(w.ci_low, 2) == pytest.approx(ref.ci_low, abs=0.011)
    assert round(w.ci_high, 2) == pytest.approx(ref.ci_high, abs=0.011)
    assert round(w.hedges_g, 2) == pytest.approx(ref.hedges_g, abs=0.011)


def test_welch_degenerate_is_not_defined_not_a_crash() -> None:
    w = stats.welch([5.0] * 4, [5.0] * 4)
    assert w.mean_diff == 0 and math.isnan(w.t) and math.isnan(w.p) and math.isnan(w.hedges_g)
    assert "zero variance" in w.note
    assert math.isnan(stats.welch([1.0], [2.0, 3.0]).p)


def test_mann_whitney_u_by_pair_counting_and_r() -> None:
    a, b = [3.0, 5.0, 5.0, 8.0], [1.0, 5.0, 2.0]
    # U of a = number of pairs (x in a, y in b) with x > y, ties counting one half.
    u = sum(1.0 if x > y else 0.5 if x == y else 0.0 for x, y in itertools.product(a, b))
    res = stats.mann_whitney(a, b)
    assert res.u == pytest.approx(u) == pytest.approx(10.0)
    assert res.r == pytest.approx(2 * u / 12 - 1)


def test_mann_whitney_exact_p_by_enumeration() -> None:
    # No ties, tiny samples: scipy uses the exact null; enumerate every split of the ranks.
    a, b = [7.0, 9.0, 12.0], [1.0, 4.0, 6.0, 8.0]
    ranks = range(1, 8)
    us = [sum(s) - 6 for s in itertools.combinations(ranks, 3)]  # U = R_a - n_a (n_a + 1) / 2
    u_obs = sum(x > y for x in a for y in b)
    mean_u = 6.0
    extreme = sum(abs(u - mean_u) >= abs(u_obs - mean_u) for u in us)
    res = stats.mann_whitney(a, b)
    assert res.u == u_obs == 11
    assert res.p == pytest.approx(extreme / len(us))


def test_rank_biserial_of_the_papers_u() -> None:
    # The paper's r follows from its U with n = 30 each: r = 2U / 900 - 1.
    for ref in paper.PAPER_MANN_WHITNEY.values():
        assert 2 * ref.u / 900 - 1 == pytest.approx(ref.r, abs=0.005)


def test_mann_whitney_all_tied_is_not_defined() -> None:
    res = stats.mann_whitney([0.0] * 5, [0.0] * 5)
    assert res.u == 12.5 and res.r == 0.0 and math.isnan(res.p)


def test_fisher_against_hypergeometric_sum() -> None:
    # Table [[3, 1], [1, 3]]: two-sided p = sum of hypergeometric probs <= P(observed).
    res = stats.fisher(3, 4, 1, 4)
    probs = {k: math.comb(4, k) * math.comb(4, 4 - k) / math.comb(8, 4) for k in range(5)}
    p_obs = probs[3]
    assert res.p == pytest.approx(sum(p for p in probs.values() if p <= p_obs + 1e-12))
    assert res.odds_ratio == pytest.approx(9.0)
    zero = stats.fisher(0, 30, 15, 30)
    assert zero.odds_ratio == 0.0 and 0 < zero.p < 1e-4


def _frame(values: dict[tuple[str, str], list[float]], metric: str) -> pd.DataFrame:
    rows = [
        {"allocator": a, "repulsion": r, metric: v} for (a, r), vs in values.items() for v in vs
    ]
    return pd.DataFrame(rows)


CELL_VALUES = {
    ("ga", "on"): [10.0, 12.0, 11.0, 13.0],
    ("greedy", "on"): [9.0, 8.0, 10.0, 9.0],
    ("ga", "off"): [7.0, 6.0, 8.0, 5.0],
    ("greedy", "off"): [9.0, 11.0, 10.0, 10.0],
}


def test_ols_interaction_is_difference_of_differences_with_pooled_se() -> None:
    m = {k: np.mean(v) for k, v in CELL_VALUES.items()}
    est = (m["ga", "on"] - m["greedy", "on"]) - (m["ga", "off"] - m["greedy", "off"])
    ssr = sum(float(np.sum((np.array(v) - np.mean(v)) ** 2)) for v in CELL_VALUES.values())
    df = 16 - 4
    se = math.sqrt(ssr / df * 4 * (1 / 4))
    res = stats.ols_interaction(_frame(CELL_VALUES, "y"), "y")
    assert res.estimate == pytest.approx(est) == pytest.approx(6.0)
    half = sps.t.ppf(0.975, df) * se
    assert res.ci_low == pytest.approx(est - half) and res.ci_high == pytest.approx(est + half)
    assert res.p == pytest.approx(2 * sps.t.sf(abs(est / se), df))
    assert 0 < res.p_robust < 1


def test_ols_interaction_zero_variance_is_not_defined() -> None:
    flat = {k: [float(i)] * 3 for i, k in enumerate(CELL_VALUES)}
    res = stats.ols_interaction(_frame(flat, "y"), "y")
    assert math.isnan(res.p) and "zero residual variance" in res.note


def test_ols_interaction_takes_a_cell_of_one_episode() -> None:
    """A cell of one episode still fits (its mean is that episode); a missing cell does not."""
    cells = {**CELL_VALUES, ("ga", "on"): [11.5]}
    res = stats.ols_interaction(_frame(cells, "y"), "y")
    m = {k: np.mean(v) for k, v in cells.items()}
    est = (m["ga", "on"] - m["greedy", "on"]) - (m["ga", "off"] - m["greedy", "off"])
    assert res.estimate == pytest.approx(est) and math.isfinite(res.p)
    missing = {k: v for k, v in CELL_VALUES.items() if k != ("ga", "on")}
    gone = stats.ols_interaction(_frame(missing, "y"), "y")
    assert math.isnan(gone.estimate) and gone.note == "needs every cell and > 4 episodes"


def test_poisson_interaction_is_log_ratio_of_ratios() -> None:
    counts = {
        ("ga", "on"): [1, 2, 0, 1],
        ("greedy", "on"): [2, 1, 1, 2],
        ("ga", "off"): [3, 2, 4, 3],
        ("greedy", "off"): [2, 3, 2, 3],
    }
    frame = _frame({k: [float(x) for x in v] for k, v in counts.items()}, "v")
    tot = {k: sum(v) for k, v in counts.items()}
    est = math.log(tot["ga", "on"] / tot["greedy", "on"]) - math.log(
        tot["ga", "off"] / tot["greedy", "off"]
    )
    se = math.sqrt(sum(1.0 / t for t in tot.values()))  # Wald SE of a saturated Poisson model
    res = stats.count_interaction(frame, "v")
    assert res.model == "Poisson GLM" and res.note == ""
    assert res.estimate == pytest.approx(est, rel=1e-6)
    assert res.p == pytest.approx(2 * sps.norm.sf(abs(est / se)), rel=1e-4)


OVERDISPERSED = {
    ("ga", "on"): [0, 9, 0, 12, 1],
    ("greedy", "on"): [14, 0, 1, 0, 10],
    ("ga", "off"): [20, 0, 2, 0, 25],
    ("greedy", "off"): [0, 30, 1, 15, 0],
}


def _saturated_fit(counts: dict[tuple[str, str], list[int]]) -> tuple[dict, float, float]:
    """Cell means (every log-link GLM's fit of a saturated 2 x 2), Pearson chi2/df, CT alpha."""
    means = {k: float(np.mean(v)) for k, v in counts.items()}
    pairs = [(float(y), means[k]) for k, v in counts.items() for y in v]
    dispersion = sum((y - mu) ** 2 / mu for y, mu in pairs) / (len(pairs) - 4)
    alpha = sum((y - mu) ** 2 - y for y, mu in pairs) / sum(mu * mu for _, mu in pairs)
    return means, dispersion, alpha


def test_overdispersed_counts_switch_to_negative_binomial() -> None:
    """NB with the Cameron-Trivedi alpha: the saturated model's estimate, Wald SE and CI by hand."""
    frame = _frame({k: [float(x) for x in v] for k, v in OVERDISPERSED.items()}, "v")
    means, dispersion, alpha = _saturated_fit(OVERDISPERSED)
    assert dispersion > stats.OVERDISPERSION_LIMIT and alpha > stats.MIN_NB_ALPHA
    res = stats.count_interaction(frame, "v")
    assert res.model == f"negative binomial GLM (alpha = {alpha:.3g})"
    assert res.note == f"Poisson overdispersed (Pearson chi2/df = {dispersion:.2f})"
    est = math.log(means["ga", "on"] / means["greedy", "on"]) - math.log(
        means["ga", "off"] / means["greedy", "off"]
    )
    # var(log mean of a cell) = V(mu) / (n mu^2) = (1 / mu + alpha) / n for NB's V = mu + a mu^2
    se = math.sqrt(sum((1.0 / mu + alpha) / len(OVERDISPERSED[k]) for k, mu in means.items()))
    half = sps.norm.ppf(0.975) * se
    assert res.estimate == pytest.approx(est, rel=1e-6)
    assert res.ci_low == pytest.approx(est - half, rel=1e-4)
    assert res.ci_high == pytest.approx(est + half, rel=1e-4)
    assert res.p == pytest.approx(2 * sps.norm.sf(abs(est / se)), rel=1e-4)


def test_overdispersion_just_at_the_limit_stays_poisson() -> None:
    """Pearson chi2/df at OVERDISPERSION_LIMIT (up to IRLS rounding) keeps the Poisson model."""
    # two episodes per cell at mu -+ d: chi2 = 4 * 2 d^2 / mu on 8 - 4 df = 1.5 at mu 12, d 3
    mu, d = 12.0, 3.0
    cells = {key: [mu - d, mu + d] for key in CELL_VALUES}
    assert _saturated_fit(cells)[1] == pytest.approx(stats.OVERDISPERSION_LIMIT)
    res = stats.count_interaction(_frame(cells, "v"), "v")
    assert res.model == "Poisson GLM" and res.note == ""


def test_count_interaction_needs_every_cell_and_more_than_four_episodes() -> None:
    one_each = {k: [float(i + 1)] for i, k in enumerate(CELL_VALUES)}
    res = stats.count_interaction(_frame(one_each, "v"), "v")
    assert math.isnan(res.estimate) and res.note == "needs every cell and > 4 episodes"
    five = {**one_each, ("ga", "on"): [1.0, 2.0]}
    assert math.isfinite(stats.count_interaction(_frame(five, "v"), "v").estimate)
    three_cells = {k: v for k, v in OVERDISPERSED.items() if k != ("ga", "on")}
    res = stats.count_interaction(_frame(three_cells, "v"), "v")
    assert math.isnan(res.estimate) and res.model == "Poisson GLM"


def test_all_zero_cells_are_regularised_and_said_so() -> None:
    counts = {
        ("ga", "on"): [0.0] * 6,
        ("greedy", "on"): [0.0] * 6,
        ("ga", "off"): [3.0, 1.0, 0.0, 2.0, 4.0, 1.0],
        ("greedy", "off"): [3.0, 2.0, 4.0, 3.0, 2.0, 4.0],
    }
    res = stats.count_interaction(_frame(counts, "v"), "v")
    assert "quasi-separation" in res.note and math.isfinite(res.estimate)
    assert math.isfinite(res.ci_low) and 0 <= res.p <= 1
    nothing = {k: [0.0] * 6 for k in counts}
    empty = stats.count_interaction(_frame(nothing, "v"), "v")
    assert math.isnan(empty.estimate) and "no violation-step" in empty.note


def test_overdispersion_without_mean_variance_growth_is_quasi_poisson() -> None:
    # Two episodes per cell at mu -+ 2, mu = 32/7: Pearson chi2 = 4 * 8 / mu = 7 on 4 df (1.75),
    # but sum((y - mu)^2 - y) < 0, so the NB alpha is not positive: quasi-Poisson, SE * sqrt(1.75).
    mu = 32.0 / 7.0
    cells = {key: [mu - 2.0, mu + 2.0] for key in CELL_VALUES}
    res = stats.count_interaction(_frame(cells, "v"), "v")
    assert res.model == "quasi-Poisson GLM" and "overdispersed" in res.note
    se = math.sqrt(1.75 * 4 / (2 * mu))  # Wald SE of the saturated model, scaled
    assert res.estimate == pytest.approx(0.0, abs=1e-9)
    assert res.ci_high == pytest.approx(sps.norm.ppf(0.975) * se, rel=1e-6)
