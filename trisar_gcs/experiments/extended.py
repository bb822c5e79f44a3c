"""extended.md: the allocator x avoidance grid beyond the paper, with the study's statistics.

Pure: takes summary.study_frame(rows) of an extended study and returns Markdown. Sections: every
cell's figures; ORCA against the paper's repulsion and against none, within each allocator
(Mann-Whitney + r and Fisher on drone-drone violation-steps, Welch + CI + Hedges' g on the cost
in steps, path and energy); each allocator against greedy within each avoidance level (Welch);
each allocator's distance from the best found (mean steps over the best cell's, per avoidance
level); allocation time by allocator.
"""

from __future__ import annotations

import pandas as pd

from trisar_gcs.experiments import stats
from trisar_gcs.experiments.analysis import CONTINUOUS, DRONE_DRONE, DRONE_OBSTACLE
from trisar_gcs.experiments.design import EXTENDED_ALLOCATORS, EXTENDED_AVOIDANCE
from trisar_gcs.experiments.fmt import num, pval

EXTENDED_REPORT = "extended.md"


def _cell(frame: pd.DataFrame, allocator: str, avoidance: str) -> pd.DataFrame:
    return frame[(frame["allocator"] == allocator) & (frame["avoidance"] == avoidance)]


def _ms(values: pd.Series) -> str:
    d = stats.describe(values.to_numpy(float))
    return f"{num(d.mean)} ± {num(d.sd)}"


def cell_table(frame: pd.DataFrame) -> list[str]:
    """Every cell's n, completion, mean ± sd figures and episodes with a violation."""
    lines = [
        "| allocator | avoidance | n | completed | Steps | Path (m) | Energy (%) "
        "| drone-drone violation-steps | episodes with ≥ 1 "
        "| drone-obstacle violation-steps | episodes with ≥ 1 |",
        "|---|---|---|---|---|---|---|---|---|---|---|",
    ]
    for a in EXTENDED_ALLOCATORS:
        for v in EXTENDED_AVOIDANCE:
            rows = _cell(frame, a, v)
            if rows.empty:
                continue
            n = len(rows)
            lines.append(
                f"| {a} | {v} | {n} | {int(rows['completed'].sum())}/{n} | "
                + " | ".join(_ms(rows[m]) for m, _ in CONTINUOUS)
                + f" | {_ms(rows[DRONE_DRONE])} | {int((rows[DRONE_DRONE] > 0).sum())}/{n}"
                f" | {_ms(rows[DRONE_OBSTACLE])} | {int((rows[DRONE_OBSTACLE] > 0).sum())}/{n} |"
            )
    return lines


def orca_table(frame: pd.DataFrame) -> list[str]:
    """ORCA vs each other level within each allocator: violations and what ORCA costs."""
    lines = [
        "| allocator | ORCA vs | drone-drone: Mann-Whitney U, p, r (r > 0: fewer with ORCA) "
        "| Fisher p | Δ steps [95 % CI], g | Δ path (m) [95 % CI], g | Δ energy (%) [95 % CI], g |",
        "|---|---|---|---|---|---|---|",
    ]
    for a in EXTENDED_ALLOCATORS:
        orca = _cell(frame, a, "orca")
        for other in ("repulsion", "off"):
            base = _cell(frame, a, other)
            if orca.empty or base.empty:
                continue
            mw = stats.mann_whitney(
                base[DRONE_DRONE].to_numpy(float), orca[DRONE_DRONE].to_numpy(float)
            )
            fisher = stats.fisher(
                int((base[DRONE_DRONE] > 0).sum()),
                len(base),
                int((orca[DRONE_DRONE] > 0).sum()),
                len(orca),
            )
            costs = [_welch_cell(orca[m], base[m]) for m, _ in CONTINUOUS]
            lines.append(
                f"| {a} | {other} | U = {num(mw.u, 1)}, p = {pval(mw.p)}, r = {num(mw.r)} | "
                f"{pval(fisher.p)} | " + " | ".join(costs) + " |"
            )
    return lines


def _welch_cell(a: pd.Series, b: pd.Series) -> str:
    w = stats.welch(a.to_numpy(float), b.to_numpy(float))
    return f"{num(w.mean_diff)} [{num(w.ci_low)}, {num(w.ci_high)}], g = {num(w.hedges_g)}"


def allocator_table(frame: pd.DataFrame) -> list[str]:
    """Each allocator minus greedy within each avoidance level (Welch), and its gap to the best."""
    lines = [
        "| avoidance | allocator | Δ steps vs greedy [95 % CI], g | Δ path (m), g | "
        "Δ energy (%), g | mean steps over the best allocator's |",
        "|---|---|---|---|---|---|",
    ]
    for v in EXTENDED_AVOIDANCE:
        greedy = _cell(frame, "greedy", v)
        means = {
            a: _cell(frame, a, v)["steps"].mean()
            for a in EXTENDED_ALLOCATORS
            if not _cell(frame, a, v).empty
        }
        if greedy.empty or not means:
            continue
        best = min(means.values())
        for a in EXTENDED_ALLOCATORS:
            rows = _cell(frame, a, v)
            if rows.empty:
                continue
            diffs = (
                ["—"] * 3
                if a == "greedy"
                else [_welch_cell(rows[m], greedy[m]) for m, _ in CONTINUOUS]
            )
            gap = 100.0 * (means[a] / best - 1.0)
            lines.append(f"| {v} | {a} | " + " | ".join(diffs) + f" | +{gap:.1f} % |")
    return lines


def timing_table(frame: pd.DataFrame) -> list[str]:
    """Allocation wall time per allocator over every episode of every avoidance level."""
    lines = [
        "| allocator | n | mean ms | sd ms | median ms | max ms |",
        "|---|---|---|---|---|---|",
    ]
    for a in EXTENDED_ALLOCATORS:
        values = frame[frame["allocator"] == a]["alloc_time_ms"].to_numpy(float)
        if values.size:
            d = stats.describe(values)
            lines.append(
                f"| {a} | {d.n} | {num(d.mean, 3)} | {num(d.sd, 3)} | "
                f"{num(float(pd.Series(values).median()), 3)} | {num(d.maximum, 3)} |"
            )
    return lines


def render_extended(frame: pd.DataFrame, header: list[str]) -> str:
    """Return extended.md's text for an extended study's frame, under the given header lines."""
    out = [
        *header,
        "## Every cell (mean ± sd)",
        "",
        *cell_table(frame),
        "",
        "## Does ORCA remove drone-drone violations, and what does it cost?",
        "",
        "Δ is ORCA minus the other level (Welch's t, 95 % CI, Hedges' g).",
        "",
        *orca_table(frame),
        "",
        "## Allocators against greedy, and against the best found",
        "",
        *allocator_table(frame),
        "",
        "## Allocation time by allocator",
        "",
        *timing_table(frame),
    ]
    return "\n".join(out) + "\n"
