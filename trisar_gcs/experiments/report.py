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
    DRONE_DRONE,
    DRONE_OBSTACLE,
    RepulsionRow,
    StudyAnalysis,
)
from trisar_gcs.experiments.fmt import ND, num, pval
from trisar_gcs.experiments.stats import Describe, InteractionResult

ALPHA = 0.05
_PAPER_FIELD = {
    "steps": "steps",
    "path_length_m": "path_m",
    "energy_pct": "energy_pct",
    DRONE_DRONE: "violation_steps",
}
_PRIMARY = (*dict(CONTINUOUS), DRONE_DRONE)  # the paper's table columns, in its order
_METRIC_NAME = dict(CONTINUOUS) | {
    DRONE_DRONE: "Violation-steps (drone-drone)",
    DRONE_OBSTACLE: "Drone-obstacle violation-steps",
}
_TEST_NAMES = {"greedy": "Floor vs No-GA", "ga": "No-Repulsion vs Full"}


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
    design: str = "paper"


def mean_sd(d: Describe, digits: int = 2) -> str:
    """'mean +- sd' of a sample."""
    return f"{num(d.mean, digits)} ± {num(d.sd, digits)}"


def _pct(k: int, n: int) -> str:
    return f"{k}/{n} ({100.0 * k / n:.1f} %)" if n else ND


def _variant_table(a: StudyAnalysis) -> list[str]:
    lines = [
        "| Variant | source | n | completed | Steps | Path (m) | Energy (%) "
        "| Violation-steps (drone-drone) | episodes with ≥ 1 violation |",
        "|---|---|---|---|---|---|---|---|---|",
    ]
    for v in a.variants:
        cells = [mean_sd(v.metrics[m]) for m in _PRIMARY]
        lines.append(
            f"| {v.cell.display} | this run | {v.n} | {v.completed}/{v.n} | "
            + " | ".join(cells)
            + f" | {_pct(v.with_violation, v.n)} |"
        )
        ref = paper.PAPER_TABLE[v.cell.display]
        ref_cells = [
            f"{getattr(ref, _PAPER_FIELD[m]).mean:.2f} ± {getattr(ref, _PAPER_FIELD[m]).sd:.2f}"
            for m in _PRIMARY
        ]
        n_ref = paper.PAPER_N_PER_VARIANT
        lines.append(
            f"| | paper | {n_ref} | not reported | "
            + " | ".join(ref_cells)
            + f" | {_pct(ref.episodes_with_violation, n_ref)} |"
        )
    return lines


def _obstacle_table(a: StudyAnalysis) -> list[str]:
    lines = [
        "| Variant | n | drone-obstacle violation-steps (mean ± sd) | range "
        "| episodes with ≥ 1 drone-obstacle violation |",
        "|---|---|---|---|---|",
    ]
    for v in a.variants:
        d = v.metrics[DRONE_OBSTACLE]
        lines.append(
            f"| {v.cell.display} | {v.n} | {mean_sd(d)} | {num(d.minimum, 0)} – "
            f"{num(d.maximum, 0)} | {_pct(v.with_obstacle_violation, v.n)} |"
        )
    return lines


def _welch_table(a: StudyAnalysis) -> list[str]:
    lines = [
        "| Metric | Repulsion | GA − greedy [95 % CI] | t | df | p | Hedges' g "
        "| paper: diff [95 % CI], g |",
        "|---|---|---|---|---|---|---|---|",
    ]
    for row in a.welch:
        w, ref = row.result, paper.PAPER_WELCH[(row.metric, row.repulsion)]
        lines.append(
            f"| {_METRIC_NAME[row.metric]} | {row.repulsion.upper()} | {num(w.mean_diff)} "
            f"[{num(w.ci_low)}, {num(w.ci_high)}] | {num(w.t)} | {num(w.df, 1)} | {pval(w.p)} | "
            f"{num(w.hedges_g)} | {ref.mean_diff:.2f} [{ref.ci_low:.2f}, {ref.ci_high:.2f}], "
            f"g = {ref.hedges_g:.2f} |"
        )
    return lines


def _repulsion_table(rows: Sequence[RepulsionRow], with_paper: bool) -> list[str]:
    """Mann-Whitney and Fisher, repulsion off vs on, for one count (the paper's beside if asked)."""
    paper_head = " paper: U, p, r |" if with_paper else ""
    lines = [
        f"| Allocator | off vs on | U | p | rank-biserial r |{paper_head} with ≥ 1 (off / on) "
        "| Fisher odds ratio | Fisher p |",
        "|---" * (8 + with_paper) + "|",
    ]
    for row in rows:
        mw, f, ref = row.mann_whitney, row.fisher, paper.PAPER_MANN_WHITNEY[row.allocator]
        (w_off, wo_off), (w_on, wo_on) = f.table
        ref_text = f" {ref.u:.0f}, {ref.p:.3g}, {ref.r:.2f} |" if with_paper else ""
        lines.append(
            f"| {row.allocator} | {_TEST_NAMES[row.allocator]} | {num(mw.u, 1)} | {pval(mw.p)} | "
            f"{num(mw.r)} |{ref_text} {w_off}/{w_off + wo_off} / {w_on}/{w_on + wo_on} | "
            f"{num(f.odds_ratio)} | {pval(f.p)} |"
        )
    notes = [f"- {row.allocator}: {row.mann_whitney.note}" for row in rows if row.mann_whitney.note]
    return lines + (["", *notes] if notes else [])


def _interaction_line(metric: str, r: InteractionResult, scale: str) -> str:
    return (
        f"| {_METRIC_NAME[metric]} | {r.model} | {scale} | {num(r.estimate, 3)} "
        f"[{num(r.ci_low, 3)}, {num(r.ci_high, 3)}] | {pval(r.p)} | {pval(r.p_robust)} | "
        f"{r.note or '-'} |"
    )


def _interaction_table(a: StudyAnalysis) -> list[str]:
    lines = [
        "| Metric | model | scale | interaction [95 % CI] | p | p (HC3) | note |",
        "|---|---|---|---|---|---|---|",
    ]
    for metric, _ in CONTINUOUS:
        lines.append(_interaction_line(metric, a.interactions[metric], "metric units"))
    lines.append(_interaction_line(DRONE_DRONE, a.interactions[DRONE_DRONE], "log rate ratio"))
    lines.append(_interaction_line(DRONE_DRONE, a.violation_additive, "violation-steps"))
    return lines


def _timing_section(a: StudyAnalysis) -> list[str]:
    t = a.timing
    lines = [
        "| Allocator | episodes | mean ± sd (ms) | range (ms) | paper (n = 5) |",
        "|---|---|---|---|---|",
    ]
    for alloc in ("ga", "greedy"):
        d, ref = t.time_ms[alloc], paper.PAPER_ALLOC_MS[alloc]
        lines.append(
            f"| {alloc} | {d.n} | {mean_sd(d, 3)} | {num(d.minimum, 3)} – "
            f"{num(d.maximum, 3)} | {ref.mean} ± {ref.sd} |"
        )
    ref_ratio = paper.PAPER_ALLOC_MS["ga"].mean / paper.PAPER_ALLOC_MS["greedy"].mean
    g = t.ga_generations
    lo, hi = paper.PAPER_GA_GENERATIONS
    lines += [
        "",
        f"GA / greedy ratio of mean times: {num(t.ratio_of_means, 1)} "
        f"(paper: {ref_ratio:.0f}). GA generations run: {mean_sd(g, 1)}, range "
        f"{num(g.minimum, 0)} – {num(g.maximum, 0)} (paper: {lo} – {hi}).",
    ]
    return lines


def header_lines(meta: ReportMeta, title: str = "TriSAR 2 × 2 ablation") -> list[str]:
    """Return the report's title and the run's description (backend, seeds, scenario, command)."""
    lines = [
        f"# {title}",
        "",
        f"- backend: `{meta.backend}`; episodes per variant: {meta.episodes_per_variant}; "
        f"master seed: {meta.master_seed}",
        f"- scenario: `{meta.scenario_path}` (sha256 `{meta.scenario_sha256[:16]}…`)",
    ]
    if meta.command:
        lines.append(f"- command: `{meta.command}`")
    if meta.wall_time_s is not None:
        lines.append(f"- wall time of this invocation: {meta.wall_time_s:.1f} s")
    return [*lines, "- every episode's seed and figures: `summary.csv`; records: `episodes/`", ""]


_PRIMARY_NOTE = (
    "Violation-steps are the paper's metric (docs/study.md#metrics): for "
    "every control step, every pair of drones closer than d_safe counts one violation-step, and "
    "an episode with at least one counts in the last column. Drone-obstacle violations are not "
    "in this table; they have their own section below."
)
_OBSTACLE_NOTE = (
    "The spec counts drone-obstacle violations the same way (a drone inside an obstacle's box "
    "inflated by d_safe, once per step) but logs them separately from the paper's "
    "violation-steps, so they are a secondary count here with the same tests. They are kept "
    "apart because they measure something else and would swamp the drone-drone count: in the "
    "paper's metropolis mission a leg between two neighbouring ground targets cuts an office's "
    "inflated corner, which the PSO's one-step look-ahead cannot steer around. (Before the "
    "relay stations were raised to 19 m, each relay also counted one at every step it held its "
    "station, 1 m above an office roof edge.)"
)


def _obstacle_section(a: StudyAnalysis) -> list[str]:
    inter = a.interactions[DRONE_OBSTACLE]
    return [
        "## Drone-obstacle violations (secondary, logged separately)",
        "",
        _OBSTACLE_NOTE,
        "",
        *_obstacle_table(a),
        "",
        "Repulsion off vs on within each allocator:",
        "",
        *_repulsion_table(a.repulsion_rows(DRONE_OBSTACLE), with_paper=False),
        "",
        "Allocator × repulsion interaction (count GLM, as for drone-drone):",
        "",
        "| Metric | model | scale | interaction [95 % CI] | p | p (HC3) | note |",
        "|---|---|---|---|---|---|---|",
        _interaction_line(DRONE_OBSTACLE, inter, "log rate ratio"),
    ]


def render_report(a: StudyAnalysis, meta: ReportMeta) -> str:
    """Return report.md's text."""
    out = header_lines(meta)
    out += [
        "## Four-variant table (mean ± sd)",
        "",
        *_variant_table(a),
        "",
        _PRIMARY_NOTE,
        "",
        "## GA vs greedy within each repulsion level (Welch's t)",
        "",
        *_welch_table(a),
        "",
        "## Repulsion off vs on within each allocator (drone-drone violation-steps)",
        "",
        "U and r are of the repulsion-OFF sample (r > 0: more violations without repulsion).",
        "",
        *_repulsion_table(a.repulsion_rows(DRONE_DRONE), with_paper=True),
        "",
        "## Allocator × repulsion interaction (not fitted in the paper)",
        "",
        "Two-way models `metric ~ C(allocator) * C(repulsion)` (reference levels greedy and "
        "off): the interaction is the GA effect with repulsion on minus the GA effect with "
        "repulsion off, on the model's scale. Continuous metrics: OLS (classical p, and HC3 "
        "robust p for the unequal variances). Drone-drone violation-steps: a count GLM (log "
        "link) and, for the additive scale, OLS.",
        "",
        *_interaction_table(a),
        "",
        *_obstacle_section(a),
        "",
        "## Allocation time over every episode",
        "",
        *_timing_section(a),
        "",
        "## Reading of the research questions",
        "",
        *reading.research_questions(a, ALPHA),
    ]
    if meta.figures:
        out += ["", "## Figures", ""] + [f"![{f}]({f})" for f in meta.figures]
    return "\n".join(out) + "\n"
