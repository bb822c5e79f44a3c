"""The study's statistics: Welch's t, Hedges' g, Mann-Whitney U, Fisher's test, the 2 x 2 models.

Pure: numpy, scipy and statsmodels on per-episode numbers; no files, no plotting. Every result is a
frozen dataclass whose undefined figures are NaN (zero variance, empty or all-zero data), with a
`note` saying why, so the report can print "not defined" instead of crashing or inventing a number.

The factor coding of the models is fixed here: allocator "ga" vs reference "greedy", repulsion
"on" vs reference "off", so an interaction coefficient reads "the GA effect with repulsion on minus
the GA effect with repulsion off" (on the model's scale).
"""

from __future__ import annotations

import math
import warnings
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
import pandas as pd
import statsmodels.api as sm
import statsmodels.formula.api as smf
from scipy import stats as sps

NAN = float("nan")
CONFIDENCE = 0.95
OVERDISPERSION_LIMIT = 1.5  # Pearson chi2 / df above which the Poisson model is replaced by NB
ZERO_CELL_PSEUDO_COUNT = 0.5  # Haldane-Anscombe-style correction added to an all-zero cell
MIN_NB_ALPHA = 1e-3  # below this the NB is the Poisson: overdispersion is handled quasi-Poisson

ALLOCATOR_TERM = 'C(allocator, Treatment("greedy"))[T.ga]'
REPULSION_TERM = 'C(repulsion, Treatment("off"))[T.on]'
INTERACTION_TERM = f"{ALLOCATOR_TERM}:{REPULSION_TERM}"
RHS = 'C(allocator, Treatment("greedy")) * C(repulsion, Treatment("off"))'


@dataclass(frozen=True, slots=True)
class Describe:
    """n, mean, sample sd (ddof 1), min and max of one sample; NaN where n is too small."""

    n: int
    mean: float
    sd: float
    minimum: float
    maximum: float


def describe(values: Sequence[float] | np.ndarray) -> Describe:
    """Summarise a sample; sd needs n >= 2."""
    x = np.asarray(values, dtype=float)
    if x.size == 0:
        return Describe(0, NAN, NAN, NAN, NAN)
    sd = float(np.std(x, ddof=1)) if x.size >= 2 else NAN
    return Describe(int(x.size), float(np.mean(x)), sd, float(np.min(x)), float(np.max(x)))


@dataclass(frozen=True, slots=True)
class WelchResult:
    """Welch's unequal-variance t-test of mean(a) - mean(b), with its CI and Hedges' g."""

    mean_diff: float
    ci_low: float
    ci_high: float
    t: float
    df: float
    p: float
    hedges_g: float
    note: str = ""


def welch_from_stats(a: Describe, b: Describe, confidence: float = CONFIDENCE) -> WelchResult:
    """Welch's t of a.mean - b.mean from summary statistics (Welch-Satterthwaite df).

    Hedges' g = J * (mean_a - mean_b) / s_pooled, J = 1 - 3 / (4 (n_a + n_b) - 9).
    """
    mean_a, sd_a, n_a, mean_b, sd_b, n_b = a.mean, a.sd, a.n, b.mean, b.sd, b.n
    diff = mean_a - mean_b
    if n_a < 2 or n_b < 2:
        return WelchResult(diff, NAN, NAN, NAN, NAN, NAN, NAN, "fewer than 2 episodes in a group")
    va, vb = sd_a**2 / n_a, sd_b**2 / n_b
    pooled_var = ((n_a - 1) * sd_a**2 + (n_b - 1) * sd_b**2) / (n_a + n_b - 2)
    j = 1.0 - 3.0 / (4.0 * (n_a + n_b) - 9.0)
    g = j * diff / math.sqrt(pooled_var) if pooled_var > 0 else NAN
    if va + vb == 0:
        return WelchResult(diff, NAN, NAN, NAN, NAN, NAN, g, "zero variance in both groups")
    se = math.sqrt(va + vb)
    df = (va + vb) ** 2 / (va**2 / (n_a - 1) + vb**2 / (n_b - 1))
    t = diff / se
    p = float(2.0 * sps.t.sf(abs(t), df))
    half = float(sps.t.ppf(0.5 + confidence / 2.0, df)) * se
    return WelchResult(diff, diff - half, diff + half, t, df, p, g)


def welch(
    a: Sequence[float] | np.ndarray, b: Sequence[float] | np.ndarray, confidence: float = CONFIDENCE
) -> WelchResult:
    """Welch's t-test of mean(a) - mean(b) on raw samples."""
    return welch_from_stats(describe(a), describe(b), confidence)


@dataclass(frozen=True, slots=True)
class MannWhitneyResult:
    """Two-sided Mann-Whitney U of a vs b: U of sample a, p, rank-biserial r = 2 U / (n_a n_b) - 1.

    r > 0 means a tends to be larger than b.
    """

    u: float
    p: float
    r: float
    note: str = ""


def mann_whitney(
    a: Sequence[float] | np.ndarray, b: Sequence[float] | np.ndarray
) -> MannWhitneyResult:
    """Mann-Whitney U (scipy picks exact or tie-corrected asymptotic p); all tied: p undefined."""
    x, y = np.asarray(a, dtype=float), np.asarray(b, dtype=float)
    if x.size == 0 or y.size == 0:
        return MannWhitneyResult(NAN, NAN, NAN, "an empty group")
    pooled = np.concatenate([x, y])
    if np.all(pooled == pooled[0]):
        u = x.size * y.size / 2.0
        return MannWhitneyResult(u, NAN, 0.0, "every value is the same in both groups")
    res = sps.mannwhitneyu(x, y, alternative="two-sided")
    u = float(res.statistic)
    return MannWhitneyResult(u, float(res.pvalue), 2.0 * u / (x.size * y.size) - 1.0)


@dataclass(frozen=True, slots=True)
class FisherResult:
    """Fisher's exact test on [[a with, a without], [b with, b without]]; two-sided."""

    table: tuple[tuple[int, int], tuple[int, int]]
    odds_ratio: float
    p: float


def fisher(with_a: int, n_a: int, with_b: int, n_b: int) -> FisherResult:
    """Fisher's exact test of the share of episodes with >= 1 violation, a vs b.

    The sample odds ratio is inf or NaN when a cell is zero; the p-value is always defined.
    """
    table = ((with_a, n_a - with_a), (with_b, n_b - with_b))
    if min(n_a, n_b) == 0:
        return FisherResult(table, NAN, NAN)
    with np.errstate(divide="ignore", invalid="ignore"):
        res = sps.fisher_exact(np.array(table))
    return FisherResult(table, float(res.statistic), float(res.pvalue))


@dataclass(frozen=True, slots=True)
class InteractionResult:
    """The allocator x repulsion interaction term of one model.

    estimate is on the model's scale (metric units for OLS, log rate ratio for counts);
    p_robust is the HC3 heteroscedasticity-robust p (OLS only).
    """

    model: str
    estimate: float
    ci_low: float
    ci_high: float
    p: float
    p_robust: float = NAN
    note: str = ""


def _design_frame(frame: pd.DataFrame, metric: str) -> pd.DataFrame:
    data = frame[["allocator", "repulsion", metric]].copy()
    data[metric] = data[metric].astype(float)
    return data


def ols_interaction(
    frame: pd.DataFrame, metric: str, confidence: float = CONFIDENCE
) -> InteractionResult:
    """Two-way OLS `metric ~ C(allocator) * C(repulsion)`: the interaction's estimate, CI and p.

    frame has columns allocator ("ga"|"greedy"), repulsion ("on"|"off") and metric. With a
    saturated 2 x 2 model the estimate equals the difference of the cells' mean differences.
    """
    data = _design_frame(frame, metric)
    counts = data.groupby(["allocator", "repulsion"]).size()
    if len(counts) < 4 or counts.min() < 1 or len(data) <= 4:
        return InteractionResult(
            "OLS", NAN, NAN, NAN, NAN, NAN, "needs every cell and > 4 episodes"
        )
    fit = smf.ols(f"{metric} ~ {RHS}", data=data).fit()
    est = float(fit.params[INTERACTION_TERM])
    if float(fit.ssr) <= 1e-12 * max(1.0, float(np.sum(data[metric] ** 2))):
        return InteractionResult("OLS", est, NAN, NAN, NAN, NAN, "zero residual variance")
    low, high = fit.conf_int(alpha=1.0 - confidence).loc[INTERACTION_TERM]
    robust = smf.ols(f"{metric} ~ {RHS}", data=data).fit(cov_type="HC3")
    return InteractionResult(
        "OLS",
        est,
        float(low),
        float(high),
        float(fit.pvalues[INTERACTION_TERM]),
        float(robust.pvalues[INTERACTION_TERM]),
    )


def _zero_cells(data: pd.DataFrame, metric: str) -> list[tuple[str, str]]:
    totals = data.groupby(["allocator", "repulsion"])[metric].sum()
    return [key for key, total in totals.items() if total == 0]


def _with_pseudo_counts(data: pd.DataFrame, metric: str) -> pd.DataFrame:
    """Add one pseudo-episode of ZERO_CELL_PSEUDO_COUNT to every cell (shrinks toward no effect)."""
    extra = [
        {"allocator": a, "repulsion": r, metric: ZERO_CELL_PSEUDO_COUNT}
        for a in ("ga", "greedy")
        for r in ("on", "off")
    ]
    return pd.concat([data, pd.DataFrame(extra)], ignore_index=True)


def _nb_alpha(y: np.ndarray, mu: np.ndarray) -> float:
    """Cameron-Trivedi auxiliary regression: ((y - mu)^2 - y) / mu = alpha * mu, no intercept."""
    lhs = ((y - mu) ** 2 - y) / mu
    return float(np.sum(lhs * mu) / np.sum(mu * mu))


def count_interaction(
    frame: pd.DataFrame, metric: str, confidence: float = CONFIDENCE
) -> InteractionResult:
    """Poisson GLM (log link) of a count, or negative binomial when overdispersed; interaction term.

    Overdispersed (Pearson chi2/df > OVERDISPERSION_LIMIT): NB with alpha from the Cameron-Trivedi
    auxiliary regression, or quasi-Poisson (scale = Pearson chi2/df) when that alpha is ~0.

    A cell whose every episode counts zero puts the log-rate MLE at -inf (quasi-separation); then
    every cell gets one pseudo-episode of 0.5 counts before fitting, and the note says so.
    """
    data = _design_frame(frame, metric)
    counts = data.groupby(["allocator", "repulsion"]).size()
    if len(counts) < 4 or len(data) <= 4:
        return InteractionResult(
            "Poisson GLM", NAN, NAN, NAN, NAN, NAN, "needs every cell and > 4 episodes"
        )
    if float(data[metric].sum()) == 0.0:
        return InteractionResult(
            "Poisson GLM",
            NAN,
            NAN,
            NAN,
            NAN,
            NAN,
            "no violation-step in any episode: nothing to model",
        )
    notes = []
    zero = _zero_cells(data, metric)
    if zero:
        cells = ", ".join(f"{a}/{r}" for a, r in zero)
        notes.append(
            f"quasi-separation: zero counts in every episode of {cells}; fitted with "
            f"{ZERO_CELL_PSEUDO_COUNT} pseudo-counts added to each cell, which shrinks "
            "the estimate toward no interaction"
        )
        data = _with_pseudo_counts(data, metric)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # non-integer pseudo-counts and separation warnings
        fit = smf.glm(f"{metric} ~ {RHS}", data=data, family=sm.families.Poisson()).fit()
        dispersion = float(fit.pearson_chi2 / fit.df_resid) if fit.df_resid > 0 else NAN
        model = "Poisson GLM"
        if dispersion > OVERDISPERSION_LIMIT:
            notes.append(f"Poisson overdispersed (Pearson chi2/df = {dispersion:.2f})")
            alpha = _nb_alpha(data[metric].to_numpy(float), fit.mu)
            if alpha > MIN_NB_ALPHA:
                family = sm.families.NegativeBinomial(alpha=alpha)
                fit = smf.glm(f"{metric} ~ {RHS}", data=data, family=family).fit()
                model = f"negative binomial GLM (alpha = {alpha:.3g})"
            else:  # variance not growing with the mean squared: scale the Poisson instead
                fit = smf.glm(f"{metric} ~ {RHS}", data=data, family=sm.families.Poisson()).fit(
                    scale="X2"
                )
                model = "quasi-Poisson GLM"
        low, high = fit.conf_int(alpha=1.0 - confidence).loc[INTERACTION_TERM]
    return InteractionResult(
        model,
        float(fit.params[INTERACTION_TERM]),
        float(low),
        float(high),
        float(fit.pvalues[INTERACTION_TERM]),
        NAN,
        "; ".join(notes),
    )
