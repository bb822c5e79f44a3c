"""report.md: the study's tables beside the paper's, its tests and models, and a reading of RQ1-RQ3.

Renders a StudyAnalysis (analysis.py) to Markdown; every number comes from there and every
sentence of the reading is chosen by the numbers. Undefined figures print as "not defined".
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field

from trisar_gcs.experiments import paper_reference as paper
from trisar_gcs.experiments import reading
from trisar_gcs.experiments.analysis import (
    CONTINUOUS,
    COUNT_METRIC,
    DRONE_DRONE,
    DRONE_OBSTACLE,
    StudyAnalysis,
)
from trisar_gcs.experiments.fmt import ND, num, pval
from trisar_gcs.experiments.stats import Describe, InteractionResult

ALPHA = 0.05
_PAPER_FIELD = {"steps": "steps", "path_length_m": "path_m", "energy_pct": "energy_pct",
                COUNT_METRIC: "violation_steps"}
_METRIC_NAME = dict(CONTINUOUS) | {COUNT_METRIC: "Violation-steps",
                                   DRONE_DRONE: "Drone-drone violation-steps"}


@dataclass(frozen=True, slots=True)
class ReportMeta:
    """What the run was: printed at the top of the report."""

    backend: str
    scenario_path: str
    scenario_sha256: str
    master_seed: int
    episodes_per_variant: int
    command: str = ""
    wall_time_s: float | None = None
    figures: Sequence[str] = field(default_factory=tuple)


def mean_sd(d: Describe, digits: int = 2) -> str:
    """'mean +- sd' of a sample."""
    return f"{num(d.mean, digits)} ± {num(d.sd, digits)}"


def _pct(k: int, n: int) -> str:
    return f"{k}/{n} ({100.0 * k / n:.1f} %)" if n else ND


def _variant_table(a: StudyAnalysis) -> list[str]:
    lines = ["| Variant | source | n | completed | Steps | Path (m) | Energy (%) | Violation-steps "
             "| drone-drone | drone-obstacle | episodes with ≥ 1 violation |",
             "|---|---|---|---|---|---|---|---|---|---|---|"]
    for v in a.variants:
        cells = [mean_sd(v.metrics[m]) for m in (*dict(CONTINUOUS), COUNT_METRIC, DRONE_DRONE,
                                                  DRONE_OBSTACLE)]
        lines.append(f"| {v.cell.display} | this run | {v.n} | {v.completed}/{v.n} | "
                     + " | ".join(cells) + f" | {_pct(v.with_violation, v.n)} |")
        ref = paper.PAPER_TABLE[v.cell.display]
        ref_cells = [f"{getattr(ref, _PAPER_FIELD[m]).mean:.2f} ± "
                     f"{getattr(ref, _PAPER_FIELD[m]).sd:.2f}"
                     for m in (*dict(CONTINUOUS), COUNT_METRIC)]
        n_ref = paper.PAPER_N_PER_VARIANT
        lines.append(f"| | paper | {n_ref} | not reported | " + " | ".join(ref_cells)
                     + f" | – | 0 | {_pct(ref.episodes_with_violation, n_ref)} |")
    return lines


def _welch_table(a: StudyAnalysis) -> list[str]:
    lines = ["| Metric | Repulsion | GA − greedy [95 % CI] | t | df | p | Hedges' g "
             "| paper: diff [95 % CI], g |", "|---|---|---|---|---|---|---|---|"]
    for row in a.welch:
        w, ref = row.result, paper.PAPER_WELCH[(row.metric, row.repulsion)]
        lines.append(
            f"| {_METRIC_NAME[row.metric]} | {row.repulsion.upper()} | {num(w.mean_diff)} "
            f"[{num(w.ci_low)}, {num(w.ci_high)}] | {num(w.t)} | {num(w.df, 1)} | {pval(w.p)} | "
            f"{num(w.hedges_g)} | {ref.mean_diff:.2f} [{ref.ci_low:.2f}, {ref.ci_high:.2f}], "
            f"g = {ref.hedges_g:.2f} |")
    return lines


def _repulsion_table(a: StudyAnalysis) -> list[str]:
    lines = ["| Count | Allocator | off vs on | U | p | rank-biserial r | paper: U, p, r "
             "| with ≥ 1 (off / on) | Fisher odds ratio | Fisher p |",
             "|---|---|---|---|---|---|---|---|---|---|"]
    names = {"greedy": "Floor vs No-GA", "ga": "No-Repulsion vs Full"}
    counts = {COUNT_METRIC: "all (as the paper)", DRONE_DRONE: "drone-drone only"}
    for row in a.repulsion:
        mw, f, ref = row.mann_whitney, row.fisher, paper.PAPER_MANN_WHITNEY[row.allocator]
        (w_off, wo_off), (w_on, wo_on) = f.table
        ref_text = f"{ref.u:.0f}, {ref.p:.3g}, {ref.r:.2f}" if row.metric == COUNT_METRIC else "–"
        lines.append(
            f"| {counts[row.metric]} | {row.allocator} | {names[row.allocator]} | "
            f"{num(mw.u, 1)} | {pval(mw.p)} | {num(mw.r)} | {ref_text} | "
            f"{w_off}/{w_off + wo_off} / {w_on}/{w_on + wo_on} | {num(f.odds_ratio)} | "
            f"{pval(f.p)} |")
    notes = [f"- {counts[row.metric]}, {row.allocator}: {row.mann_whitney.note}"
             for row in a.repulsion if row.mann_whitney.note]
    return lines + (["", *notes] if notes else [])


def _interaction_line(metric: str, r: InteractionResult, scale: str) -> str:
    return (f"| {_METRIC_NAME[metric]} | {r.model} | {scale} | {num(r.estimate, 3)} "
            f"[{num(r.ci_low, 3)}, {num(r.ci_high, 3)}] | {pval(r.p)} | {pval(r.p_robust)} | "
            f"{r.note or '-'} |")


def _interaction_table(a: StudyAnalysis) -> list[str]:
    lines = ["| Metric | model | scale | interaction [95 % CI] | p | p (HC3) | note |",
             "|---|---|---|---|---|---|---|"]
    for metric, _ in CONTINUOUS:
        lines.append(_interaction_line(metric, a.interactions[metric], "metric units"))
    lines.append(_interaction_line(COUNT_METRIC, a.interactions[COUNT_METRIC], "log rate ratio"))
    lines.append(_interaction_line(COUNT_METRIC, a.violation_additive, "violation-steps"))
    lines.append(_interaction_line(DRONE_DRONE, a.interactions[DRONE_DRONE], "log rate ratio"))
    return lines


def _timing_section(a: StudyAnalysis) -> list[str]:
    t = a.timing
    lines = ["| Allocator | episodes | mean ± sd (ms) | range (ms) | paper (n = 5) |",
             "|---|---|---|---|---|"]
    for alloc in ("ga", "greedy"):
        d, ref = t.time_ms[alloc], paper.PAPER_ALLOC_MS[alloc]
        lines.append(f"| {alloc} | {d.n} | {mean_sd(d, 3)} | {num(d.minimum, 3)} – "
                     f"{num(d.maximum, 3)} | {ref.mean} ± {ref.sd} |")
    ref_ratio = paper.PAPER_ALLOC_MS["ga"].mean / paper.PAPER_ALLOC_MS["greedy"].mean
    g = t.ga_generations
    lo, hi = paper.PAPER_GA_GENERATIONS
    lines += ["", f"GA / greedy ratio of mean times: {num(t.ratio_of_means, 1)} "
              f"(paper: {ref_ratio:.0f}). GA generations run: {mean_sd(g, 1)}, range "
              f"{num(g.minimum, 0)} – {num(g.maximum, 0)} (paper: {lo} – {hi})."]
    return lines


def _header(meta: ReportMeta) -> list[str]:
    lines = ["# TriSAR 2 × 2 ablation", "",
             f"- backend: `{meta.backend}`; episodes per variant: {meta.episodes_per_variant}; "
             f"master seed: {meta.master_seed}",
             f"- scenario: `{meta.scenario_path}` (sha256 `{meta.scenario_sha256[:16]}…`)"]
    if meta.command:
        lines.append(f"- command: `{meta.command}`")
    if meta.wall_time_s is not None:
        lines.append(f"- wall time of this invocation: {meta.wall_time_s:.1f} s")
    return [*lines, "- every episode's seed and figures: `summary.csv`; records: `episodes/`", ""]


def render_report(a: StudyAnalysis, meta: ReportMeta) -> str:
    """Return report.md's text."""
    out = _header(meta)
    out += ["## Four-variant table (mean ± sd)", "", *_variant_table(a), "",
            "Violation-steps are drone-drone plus drone-obstacle, as the paper combines them (it "
            "recorded no drone-obstacle violation, so its figures are all drone-drone).", "",
            "## GA vs greedy within each repulsion level (Welch's t)", "", *_welch_table(a), "",
            "## Repulsion off vs on within each allocator (violation-steps)", "",
            "U and r are of the repulsion-OFF sample (r > 0: more violations without repulsion).",
            "",
            *_repulsion_table(a), "",
            "## Allocator × repulsion interaction (not fitted in the paper)", "",
            "Two-way models `metric ~ C(allocator) * C(repulsion)` (reference levels greedy and "
            "off): the interaction is the GA effect with repulsion on minus the GA effect with "
            "repulsion off, on the model's scale. Continuous metrics: OLS (classical p, and HC3 "
            "robust p for the unequal variances). Violation-steps: a count GLM (log link) and, "
            "for the additive scale, OLS.", "", *_interaction_table(a), "",
            "## Allocation time over every episode", "", *_timing_section(a), "",
            "## Reading of the research questions", "", *reading.research_questions(a, ALPHA)]
    if meta.figures:
        out += ["", "## Figures", ""] + [f"![{f}]({f})" for f in meta.figures]
    return "\n".join(out) + "\n"
