"""The TriSAR paper's published figures, kept in one place for the report to set beside ours.

Source: docs/study.md#the-papers-results and the paper's Tables "ablation" and "anova" and its
Computational Cost section (n = 30 per variant; allocation timed on n = 5 only). Pure data.
"""

from __future__ import annotations

from dataclasses import dataclass

PAPER_N_PER_VARIANT = 30


@dataclass(frozen=True, slots=True)
class MeanSd:
    """A published mean +- standard deviation."""

    mean: float
    sd: float


@dataclass(frozen=True, slots=True)
class PaperVariantRow:
    """One row of the paper's four-variant table (keys are the variant's display name)."""

    steps: MeanSd
    path_m: MeanSd
    energy_pct: MeanSd
    violation_steps: MeanSd
    episodes_with_violation: int


PAPER_TABLE: dict[str, PaperVariantRow] = {
    "Full": PaperVariantRow(
        MeanSd(179.07, 34.15), MeanSd(355.85, 26.74), MeanSd(96.85, 17.12), MeanSd(0.00, 0.00), 0
    ),
    "No-GA": PaperVariantRow(
        MeanSd(173.77, 7.46), MeanSd(360.39, 3.14), MeanSd(92.86, 1.94), MeanSd(0.00, 0.00), 0
    ),
    "No-Repulsion": PaperVariantRow(
        MeanSd(152.63, 11.20), MeanSd(331.35, 12.70), MeanSd(71.81, 3.50), MeanSd(2.70, 3.22), 15
    ),
    "Floor": PaperVariantRow(
        MeanSd(160.30, 3.23), MeanSd(347.77, 2.76), MeanSd(74.80, 1.55), MeanSd(3.03, 1.96), 29
    ),
}


@dataclass(frozen=True, slots=True)
class PaperWelch:
    """The paper's GA - greedy mean difference, 95 % CI and Hedges' g."""

    mean_diff: float
    ci_low: float
    ci_high: float
    hedges_g: float


# (metric, repulsion "on" | "off") -> the paper's Welch row.
PAPER_WELCH: dict[tuple[str, str], PaperWelch] = {
    ("steps", "on"): PaperWelch(5.30, -7.70, 18.30, 0.21),
    ("steps", "off"): PaperWelch(-7.67, -12.00, -3.34, -0.92),
    ("path_length_m", "on"): PaperWelch(-4.54, -14.58, 5.50, -0.24),
    ("path_length_m", "off"): PaperWelch(-16.42, -21.25, -11.59, -1.76),
    ("energy_pct", "on"): PaperWelch(3.99, -2.44, 10.42, 0.32),
    ("energy_pct", "off"): PaperWelch(-2.99, -4.40, -1.58, -1.09),
}


@dataclass(frozen=True, slots=True)
class PaperMannWhitney:
    """The paper's Mann-Whitney U (repulsion off vs on), its p and rank-biserial r."""

    u: float
    p: float
    r: float


# allocator "ga" | "greedy" -> the paper's test of repulsion off vs on.
PAPER_MANN_WHITNEY: dict[str, PaperMannWhitney] = {
    "greedy": PaperMannWhitney(885.0, 4.03e-12, 0.97),
    "ga": PaperMannWhitney(675.0, 1.26e-5, 0.50),
}

PAPER_ALLOC_MS: dict[str, MeanSd] = {"ga": MeanSd(86.53, 13.83), "greedy": MeanSd(0.174, 0.039)}
PAPER_ALLOC_N = 5
PAPER_GA_GENERATIONS = (16, 19)
