"""Every statistic of the study, computed from the per-episode frame into one typed result.

Pure: takes summary.study_frame(rows), calls stats.py, returns StudyAnalysis; report.py renders it.
Comparisons follow the paper: GA - greedy within each repulsion level (Welch), repulsion off vs on
within each allocator (Mann-Whitney, Fisher), plus the interaction models it did not fit.

The paper's violation-steps are drone-drone only (the spec: every agent pair closer than d_safe
per step); drone-obstacle violation-steps are counted the same way but logged separately, so they
get the same tests as a secondary count and never enter the primary figures.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import pandas as pd

from trisar_gcs.experiments import stats
from trisar_gcs.experiments.design import CELLS, Cell, cell_of

CONTINUOUS: tuple[tuple[str, str], ...] = (
    ("steps", "Steps"),
    ("path_length_m", "Path (m)"),
    ("energy_pct", "Energy (%)"),
)
DRONE_DRONE = "violations_drone_drone"  # the paper's violation-steps: the primary count
DRONE_OBSTACLE = "violations_drone_obstacle"  # logged separately: the secondary count
COUNTS = (DRONE_DRONE, DRONE_OBSTACLE)


@dataclass(frozen=True, slots=True)
class VariantSummary:
    """The four-variant table's row for one variant."""

    cell: Cell
    n: int
    completed: int
    metrics: dict[str, stats.Describe]  # CONTINUOUS keys and COUNTS
    with_violation: int  # episodes with >= 1 drone-drone violation-step (the paper's column)
    with_obstacle_violation: int  # episodes with >= 1 drone-obstacle violation-step


@dataclass(frozen=True, slots=True)
class WelchRow:
    """GA - greedy for one metric at one repulsion level."""

    metric: str
    repulsion: str
    result: stats.WelchResult


@dataclass(frozen=True, slots=True)
class RepulsionRow:
    """Repulsion off vs on within one allocator: a violation count and episodes with one."""

    allocator: str
    metric: str
    mann_whitney: stats.MannWhitneyResult
    fisher: stats.FisherResult


@dataclass(frozen=True, slots=True)
class AllocationTiming:
    """Allocation wall time per allocator over every episode, and the GA's generations."""

    time_ms: dict[str, stats.Describe]
    ratio_of_means: float
    ga_generations: stats.Describe


@dataclass(frozen=True, slots=True)
class StudyAnalysis:
    """Everything report.md says, as numbers."""

    variants: tuple[VariantSummary, ...]
    welch: tuple[WelchRow, ...]
    repulsion: tuple[RepulsionRow, ...]  # DRONE_DRONE rows first (the paper's), then DRONE_OBSTACLE
    interactions: dict[str, stats.InteractionResult]  # continuous (OLS) and COUNTS (GLM)
    violation_additive: stats.InteractionResult  # OLS on drone-drone: difference of differences
    timing: AllocationTiming

    def repulsion_rows(self, metric: str = DRONE_DRONE) -> tuple[RepulsionRow, ...]:
        """The repulsion off-vs-on tests of one count, greedy first."""
        return tuple(r for r in self.repulsion if r.metric == metric)

    @property
    def n_episodes(self) -> int:
        """Episodes in the analysis, all variants."""
        return sum(v.n for v in self.variants)


def _cell_rows(frame: pd.DataFrame, cell: Cell) -> pd.DataFrame:
    return frame[frame["variant"] == cell.key]


def _variant_summary(frame: pd.DataFrame, cell: Cell) -> VariantSummary:
    rows = _cell_rows(frame, cell)
    metrics = {m: stats.describe(rows[m].to_numpy(float)) for m, _ in CONTINUOUS}
    metrics |= {m: stats.describe(rows[m].to_numpy(float)) for m in COUNTS}
    return VariantSummary(
        cell,
        len(rows),
        int(rows["completed"].sum()),
        metrics,
        int((rows[DRONE_DRONE] > 0).sum()),
        int((rows[DRONE_OBSTACLE] > 0).sum()),
    )


def _values(frame: pd.DataFrame, allocator: str, repulsion: str, metric: str) -> np.ndarray:
    return _cell_rows(frame, cell_of(allocator, repulsion))[metric].to_numpy(float)


def _welch_rows(frame: pd.DataFrame) -> tuple[WelchRow, ...]:
    return tuple(
        WelchRow(
            metric,
            rep,
            stats.welch(_values(frame, "ga", rep, metric), _values(frame, "greedy", rep, metric)),
        )
        for metric, _ in CONTINUOUS
        for rep in ("on", "off")
    )


def _repulsion_rows(frame: pd.DataFrame) -> tuple[RepulsionRow, ...]:
    out = []
    for metric in COUNTS:
        for alloc in ("greedy", "ga"):
            off = _values(frame, alloc, "off", metric)
            on = _values(frame, alloc, "on", metric)
            fisher = stats.fisher(int(np.sum(off > 0)), off.size, int(np.sum(on > 0)), on.size)
            out.append(RepulsionRow(alloc, metric, stats.mann_whitney(off, on), fisher))
    return tuple(out)


def _timing(frame: pd.DataFrame) -> AllocationTiming:
    times = {
        a: stats.describe(frame[frame["allocator"] == a]["alloc_time_ms"].to_numpy(float))
        for a in ("ga", "greedy")
    }
    greedy_mean = times["greedy"].mean
    ratio = times["ga"].mean / greedy_mean if greedy_mean > 0 else stats.NAN
    gens = stats.describe(frame[frame["allocator"] == "ga"]["generations"].to_numpy(float))
    return AllocationTiming(times, ratio, gens)


def analyse(frame: pd.DataFrame) -> StudyAnalysis:
    """Compute the whole study's statistics from summary.study_frame(rows)."""
    interactions = {m: stats.ols_interaction(frame, m) for m, _ in CONTINUOUS}
    interactions |= {m: stats.count_interaction(frame, m) for m in COUNTS}
    return StudyAnalysis(
        variants=tuple(_variant_summary(frame, c) for c in CELLS),
        welch=_welch_rows(frame),
        repulsion=_repulsion_rows(frame),
        interactions=interactions,
        violation_additive=stats.ols_interaction(frame, DRONE_DRONE),
        timing=_timing(frame),
    )
