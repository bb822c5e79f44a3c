"""report.md from fixed per-episode data: tables, degenerate cases, and the conditional reading."""

from __future__ import annotations

import numpy as np

from trisar_gcs.experiments.analysis import analyse
from trisar_gcs.experiments.design import CELLS
from trisar_gcs.experiments.report import ReportMeta, render_report
from trisar_gcs.experiments.summary import (
    SummaryRow,
    read_summary,
    study_frame,
    summary_csv,
    write_summary,
)

META = ReportMeta("kinematic", "mission_files/metropolis.toml", "0" * 64, 7, 8)


def _rows(steps: dict[str, list[float]], viol: dict[str, list[int]]) -> list[SummaryRow]:
    rows = []
    for cell in CELLS:
        for k, (s, v) in enumerate(zip(steps[cell.key], viol[cell.key], strict=True)):
            ga = cell.allocator == "ga"
            rows.append(
                SummaryRow(
                    cell.key,
                    1000 * CELLS.index(cell) + k,
                    True,
                    int(s),
                    2.0 * s,
                    0.5 * s,
                    v,
                    0,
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
        "variant,seed,completed,steps,path_length_m,energy_pct,"
        "violations_drone_drone,violations_drone_obstacle,alloc_time_ms,generations"
    )
    back = read_summary(path)
    assert sorted(back, key=lambda r: r.seed) == sorted(rows, key=lambda r: r.seed)
    assert summary_csv(back) == path.read_text()
    assert not list(tmp_path.glob(".*.tmp"))
