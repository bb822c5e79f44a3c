"""report.md from fixed per-episode data: tables, degenerate cases, and the conditional reading."""

from __future__ import annotations

import numpy as np
from scipy import stats as sps

from trisar_gcs.experiments import stats
from trisar_gcs.experiments.analysis import DRONE_DRONE, DRONE_OBSTACLE, analyse
from trisar_gcs.experiments.design import CELLS
from trisar_gcs.experiments.fmt import pval
from trisar_gcs.experiments.report import ReportMeta, render_report
from trisar_gcs.experiments.summary import (
    SummaryRow,
    read_summary,
    study_frame,
    summary_csv,
    write_summary,
)

META = ReportMeta("kinematic", "mission_files/metropolis.toml", "0" * 64, 7, 8)


def _rows(
    steps: dict[str, list[float]],
    viol: dict[str, list[int]],
    obstacle: dict[str, list[int]] | None = None,
) -> list[SummaryRow]:
    """Rows with drone-drone counts viol and drone-obstacle counts obstacle (default zero)."""
    rows = []
    for cell in CELLS:
        obs = obstacle[cell.key] if obstacle else [0] * len(steps[cell.key])
        for k, (s, v, o) in enumerate(zip(steps[cell.key], viol[cell.key], obs, strict=True)):
            ga = cell.allocator == "ga"
            rows.append(
                SummaryRow(
                    cell.key,
                    cell.allocator,
                    cell.avoidance,
                    1000 * CELLS.index(cell) + k,
                    True,
                    int(s),
                    2.0 * s,
                    0.5 * s,
                    v,
                    o,
                    3.0 + 0.1 * k if ga else 0.2,
                    17 if ga else 0,
                )
            )
    return rows


def _conditional_data() -> list[SummaryRow]:
    """GA clearly better only with repulsion off; violations only with repulsion off."""
    rng = np.random.default_rng(11)
    base = {"full": 170.0, "no-ga": 170.0, "no-repulsion": 140.0, "floor": 165.0}
    steps = {k: list(np.round(b + rng.normal(0, 3, 8))) for k, b in base.items()}
    viol = {
        "full": [0] * 8,
        "no-ga": [0] * 8,
        "no-repulsion": [0, 2, 0, 3, 1, 0, 4, 0],
        "floor": [3, 2, 4, 3, 2, 5, 3, 4],
    }
    return _rows(steps, viol)


def test_report_tables_and_reading_follow_the_numbers() -> None:
    text = render_report(analyse(study_frame(_conditional_data())), META)
    assert "| Full | this run | 8 | 8/8 |" in text
    assert "| | paper | 30 | not reported | 179.07 ± 34.15 | 355.85 ± 26.74" in text
    assert "No-Repulsion | this run" in text and "4/8 (50.0 %)" in text
    assert "885, 4.03e-12, 0.97" in text  # the paper's Mann-Whitney beside ours
    assert "**RQ1 (GA vs greedy efficiency): conditionally: only with repulsion OFF.**" in text
    assert "**RQ2 (repulsion vs violations): yes, under both allocators.**" in text
    assert "quasi-separation" in text  # both repulsion-on cells are all zero
    assert "GA / greedy ratio of mean times: 16.8" in text  # 3.35 ms / 0.2 ms


def _obstacle_counts(seed: int) -> dict[str, list[int]]:
    """Large drone-obstacle counts in every episode, as the relays' roof-edge stations give."""
    rng = np.random.default_rng(seed)
    return {c.key: [int(x) for x in rng.integers(100, 291, size=8)] for c in CELLS}


def _mean_sd(x: list[int]) -> str:
    return f"{np.mean(x):.2f} ± {np.std(x, ddof=1):.2f}"


def test_primary_violation_figures_are_drone_drone_and_obstacles_are_apart() -> None:
    rows = _conditional_data()
    obstacle = _obstacle_counts(5)
    rows = _rows(
        {c.key: [r.steps for r in rows if r.variant == c.key] for c in CELLS},
        {c.key: [r.violations_drone_drone for r in rows if r.variant == c.key] for c in CELLS},
        obstacle,
    )
    frame = study_frame(rows)
    a = analyse(frame)
    text = render_report(a, META)
    dd = {c.key: [r.violations_drone_drone for r in rows if r.variant == c.key] for c in CELLS}
    # The paper's table: drone-drone means and episodes with a drone-drone violation only.
    assert "| Violation-steps (drone-drone) | episodes with ≥ 1 violation |" in text
    assert f"| {_mean_sd(dd['no-repulsion'])} | 4/8 (50.0 %) |" in text
    assert f"| {_mean_sd(dd['full'])} | 0/8 (0.0 %) |" in text  # 8/8 if obstacles leaked in
    # Mann-Whitney and Fisher on drone-drone, against scipy directly.
    u = sps.mannwhitneyu(dd["floor"], dd["no-ga"], alternative="two-sided")
    greedy = a.repulsion_rows()[0]
    assert greedy.allocator == "greedy" and greedy.metric == DRONE_DRONE
    assert greedy.mann_whitney.u == u.statistic and greedy.mann_whitney.p == u.pvalue
    assert greedy.fisher.table == ((8, 0), (0, 8))
    assert f"| greedy | Floor vs No-GA | {u.statistic:.1f} | {u.pvalue:.2e} | 1.00 |" in text
    expected = stats.count_interaction(frame, DRONE_DRONE)
    assert a.interactions[DRONE_DRONE].estimate == expected.estimate
    assert "**RQ2 (repulsion vs violations): yes, under both allocators.**" in text
    # The secondary block: its own table, tests and count model, with the reason it is apart.
    secondary = text[text.index("## Drone-obstacle violations (secondary") :]
    assert "cuts an office's inflated corner" in secondary
    full_obs = obstacle["full"]
    assert (
        f"| Full | 8 | {_mean_sd(full_obs)} | {min(full_obs)} – {max(full_obs)} | 8/8 (100.0 %) |"
    ) in secondary
    u_obs = sps.mannwhitneyu(obstacle["floor"], obstacle["no-ga"], alternative="two-sided")
    assert (
        f"| greedy | Floor vs No-GA | {u_obs.statistic:.1f} | {pval(u_obs.pvalue)} |" in secondary
    )
    obs_model = a.interactions[DRONE_OBSTACLE]
    assert obs_model.estimate == stats.count_interaction(frame, DRONE_OBSTACLE).estimate
    assert "Secondary, not the paper's metric: on drone-obstacle violation-steps" in text


def test_obstacle_steps_alone_do_not_answer_rq2() -> None:
    flat = {c.key: [150.0 + (k % 3) for k in range(8)] for c in CELLS}
    none = {c.key: [0] * 8 for c in CELLS}
    text = render_report(analyse(study_frame(_rows(flat, none, _obstacle_counts(9)))), META)
    assert "cannot be answered from this run" in text
    assert "no violation-step in any episode" in text  # the drone-drone count model
    assert "| 0.00 ± 0.00 | 0/8 (0.0 %) |" in text
    assert "Secondary, not the paper's metric" in text


def test_reading_changes_when_the_data_do() -> None:
    flat = {c.key: [150.0 + (k % 3) for k in range(8)] for c in CELLS}
    none = {c.key: [0] * 8 for c in CELLS}
    text = render_report(analyse(study_frame(_rows(flat, none))), META)
    assert "no detectable efficiency advantage of GA at either repulsion level" in text
    assert "cannot be answered from this run" in text
    assert "no violation-step in any episode" in text


def test_degenerate_data_print_not_defined_instead_of_crashing() -> None:
    same = {c.key: [100.0] * 4 for c in CELLS}
    zeros = {c.key: [0] * 4 for c in CELLS}
    text = render_report(analyse(study_frame(_rows(same, zeros))), META)
    assert "not defined" in text
    assert "0.00 [not defined, not defined]" in text  # Welch CI of identical constant samples
    assert "zero residual variance" in text  # OLS interaction with no residual


def test_partial_study_with_a_missing_variant_still_renders() -> None:
    rows = [r for r in _conditional_data() if r.variant != "floor"]
    text = render_report(analyse(study_frame(rows)), META)
    assert "| Floor | this run | 0 | 0/0 |" in text
    assert "needs every cell" in text


def test_summary_csv_round_trip_and_column_order(tmp_path) -> None:  # type: ignore[no-untyped-def]
    rows = _conditional_data()
    path = tmp_path / "summary.csv"
    write_summary(rows, path)
    header = path.read_text().splitlines()[0]
    assert header == (
        "variant,allocator,avoidance,seed,completed,steps,path_length_m,energy_pct,"
        "violations_drone_drone,violations_drone_obstacle,alloc_time_ms,generations"
    )
    back = read_summary(path)
    assert sorted(back, key=lambda r: r.seed) == sorted(rows, key=lambda r: r.seed)
    assert summary_csv(back) == path.read_text()
    assert not list(tmp_path.glob(".*.tmp"))
