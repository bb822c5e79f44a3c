"""The plain-language reading of RQ1-RQ3, chosen sentence by sentence from the numbers.

RQ1: does GA allocation improve mission efficiency over greedy? RQ2: does reactive repulsion reduce
collision-threshold violations? RQ3: does repulsion's safety effect depend on the allocator?
(The paper's questions.) A CI that excludes zero, or p < alpha, is what "detectable" means here.
Violations are the paper's drone-drone violation-steps; drone-obstacle ones get one secondary
sentence under RQ2.
"""

from __future__ import annotations

import math

from trisar_gcs.experiments.analysis import (
    CONTINUOUS,
    DRONE_DRONE,
    DRONE_OBSTACLE,
    StudyAnalysis,
)
from trisar_gcs.experiments.fmt import num, pval

_LOWER = {"steps": "fewer steps", "path_length_m": "shorter paths", "energy_pct": "less energy"}
_HIGHER = {"steps": "more steps", "path_length_m": "longer paths", "energy_pct": "more energy"}


def _join(items: list[str]) -> str:
    if len(items) <= 1:
        return "".join(items)
    return ", ".join(items[:-1]) + " and " + items[-1]


def _significant(p: float, alpha: float) -> bool:
    return not math.isnan(p) and p < alpha


def _rq1_level(a: StudyAnalysis, repulsion: str) -> tuple[str, int]:
    rows = [r for r in a.welch if r.repulsion == repulsion]
    better = [_LOWER[r.metric] for r in rows if r.result.ci_high < 0]
    worse = [_HIGHER[r.metric] for r in rows if r.result.ci_low > 0]
    undefined = [r.metric for r in rows if math.isnan(r.result.ci_low)]
    parts = []
    if better:
        parts.append(f"GA gives {_join(better)} than greedy (95 % CI excludes zero)")
    if worse:
        parts.append(f"GA gives {_join(worse)} than greedy")
    if not better and not worse:
        parts.append("no GA-vs-greedy difference has a CI that excludes zero")
    if undefined:
        parts.append(f"the test is not defined for {_join(undefined)} (zero variance)")
    names = dict(CONTINUOUS)
    gs = ", ".join(f"{names[r.metric]} g = {num(r.result.hedges_g)}" for r in rows)
    return f"with repulsion {repulsion.upper()}, " + "; ".join(parts) + f" ({gs})", len(better)


def _rq1(a: StudyAnalysis, alpha: float) -> str:
    on_text, on_better = _rq1_level(a, "on")
    off_text, off_better = _rq1_level(a, "off")
    n = len(CONTINUOUS)
    if on_better == n and off_better == n:
        verdict = "yes, under both repulsion levels"
    elif on_better == 0 and off_better == 0:
        verdict = "no detectable efficiency advantage of GA at either repulsion level"
    elif on_better == 0 or off_better == 0:
        level = "OFF" if on_better == 0 else "ON"
        verdict = f"conditionally: only with repulsion {level}"
    else:
        verdict = "partly, on some metrics at each repulsion level"
    inter = [name for m, name in CONTINUOUS if _significant(a.interactions[m].p, alpha)]
    inter_text = (
        f"The allocator × repulsion interaction is detectable for {_join(inter)}."
        if inter
        else "No allocator × repulsion interaction is detectable for the "
        f"efficiency metrics (OLS p ≥ {alpha:.2f} for each)."
    )
    return (
        f"**RQ1 (GA vs greedy efficiency): {verdict}.** {on_text[0].upper()}{on_text[1:]}; "
        f"{off_text}. {inter_text}"
    )


def _rq2(a: StudyAnalysis, alpha: float) -> str:
    if all(v.metrics[DRONE_DRONE].maximum == 0 for v in a.variants if v.n):
        return (
            "**RQ2 (repulsion vs violations): cannot be answered from this run**: no "
            "episode of any variant had a drone-drone violation-step, with or without "
            f"repulsion. {_rq2_obstacle(a, alpha)}"
        )
    parts, confirmed = [], 0
    for row in a.repulsion_rows():
        mw, f = row.mann_whitney, row.fisher
        effect = _significant(mw.p, alpha) and mw.r > 0
        confirmed += effect
        word = "fewer" if effect else "no detectably fewer"
        lead = "under" if parts else "Under"
        parts.append(
            f"{lead} {row.allocator} allocation, repulsion ON gives {word} "
            f"drone-drone violation-steps (Mann-Whitney U = {num(mw.u, 1)}, "
            f"p = {pval(mw.p)}, r = {num(mw.r)}; Fisher p = {pval(f.p)} on episodes "
            "with a violation)"
        )
    verdict = {2: "yes, under both allocators", 1: "under one allocator only", 0: "not detectably"}
    return (
        f"**RQ2 (repulsion vs violations): {verdict[confirmed]}.** "
        + "; ".join(parts)
        + f". {_rq2_obstacle(a, alpha)}"
    )


def _rq2_obstacle(a: StudyAnalysis, alpha: float) -> str:
    """The same question on the secondary count, drone-obstacle violation-steps."""
    if all(v.metrics[DRONE_OBSTACLE].maximum == 0 for v in a.variants if v.n):
        return "(Secondary: no episode had a drone-obstacle violation-step.)"
    parts = []
    for row in a.repulsion_rows(DRONE_OBSTACLE):
        mw = row.mann_whitney
        effect = _significant(mw.p, alpha) and mw.r > 0
        parts.append(
            f"under {row.allocator}, {'fewer' if effect else 'no detectable reduction'} "
            f"(p = {pval(mw.p)}, r = {num(mw.r)})"
        )
    means = ", ".join(f"{v.cell.display} {num(v.metrics[DRONE_OBSTACLE].mean)}" for v in a.variants)
    return (
        f"(Secondary, not the paper's metric: on drone-obstacle violation-steps, means "
        f"{means}, repulsion ON gives: " + "; ".join(parts) + ".)"
    )


def _rq3(a: StudyAnalysis, alpha: float) -> str:
    count = a.interactions[DRONE_DRONE]
    rs = {row.allocator: row.mann_whitney.r for row in a.repulsion_rows()}
    r_text = f"rank-biserial r = {num(rs['greedy'])} under greedy vs {num(rs['ga'])} under GA"
    if math.isnan(count.p):
        verdict = "not testable in the count model"
        detail = f"the count model is not defined ({count.note})"
    else:
        verdict = (
            "yes, a detectable interaction"
            if _significant(count.p, alpha)
            else "no detectable interaction"
        )
        model = count.model[0].upper() + count.model[1:]
        detail = (
            f"{model} interaction = {num(count.estimate, 3)} on the log-rate scale, "
            f"95 % CI [{num(count.ci_low, 3)}, {num(count.ci_high, 3)}], p = {pval(count.p)}"
        )
        if count.note:
            detail += f" ({count.note})"
    add = a.violation_additive
    additive = (
        f"; on the additive scale (OLS) the difference of differences is "
        f"{num(add.estimate)} drone-drone violation-steps, p = {pval(add.p)}"
    )
    return (
        f"**RQ3 (does repulsion's safety effect depend on the allocator?): {verdict}.** "
        f"{detail}{additive}; {r_text}."
    )


def research_questions(a: StudyAnalysis, alpha: float) -> list[str]:
    """Return one paragraph per research question, each a Markdown line."""
    return [_rq1(a, alpha), "", _rq2(a, alpha), "", _rq3(a, alpha)]
