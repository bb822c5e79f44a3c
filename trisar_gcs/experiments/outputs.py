"""From the records in DIR to summary.csv, report.md and the figures: the study's write-up.

Runs after (or without) the runner: everything here is recomputed from the episode records, so a
resumed or partial study writes the same files from the same records.
"""

from __future__ import annotations

from dataclasses import replace
from pathlib import Path

from trisar_gcs.atomic_files import atomic_write_text
from trisar_gcs.experiments import figures
from trisar_gcs.experiments.analysis import analyse
from trisar_gcs.experiments.design import CELLS, DESIGNS
from trisar_gcs.experiments.extended import EXTENDED_REPORT, render_extended
from trisar_gcs.experiments.report import ReportMeta, header_lines, render_report
from trisar_gcs.experiments.runner import SUMMARY, collect_rows, episode_dir
from trisar_gcs.experiments.seeds import study_jobs
from trisar_gcs.experiments.summary import study_frame, write_summary
from trisar_gcs.experiments.worker import EPISODES_DIR
from trisar_gcs.mission.scenario import Scenario

REPORT = "report.md"


def write_outputs(out_dir: Path, scenario: Scenario, meta: ReportMeta) -> list[Path]:
    """Write summary.csv, the figures and report.md for the planned episodes that exist.

    report.md and its figures cover the paper's four cells; an extended study also gets
    extended.md over every cell.
    """
    jobs = study_jobs(meta.master_seed, meta.episodes_per_variant, DESIGNS[meta.design])
    rows = collect_rows(out_dir, jobs)
    write_summary(rows, out_dir / SUMMARY)
    everything = study_frame(rows)
    frame = everything[everything["variant"].isin([c.key for c in CELLS])]
    extra = []
    if meta.design == "extended":
        title = "TriSAR extended study: allocator × avoidance"
        extra.append(out_dir / EXTENDED_REPORT)
        atomic_write_text(extra[0], render_extended(everything, header_lines(meta, title)))
    written = [
        figures.boxplots(frame, out_dir / figures.BOXPLOTS),
        figures.violations(frame, out_dir / figures.VIOLATIONS),
    ]
    names = {(j.variant, j.seed): episode_dir(out_dir, j).name for j in jobs}
    obstacles = [(b.min_enu_m, b.max_enu_m) for b in scenario.obstacles]
    traj = figures.trajectories(
        frame, out_dir / EPISODES_DIR, names, obstacles, out_dir / figures.TRAJECTORIES
    )
    if traj is not None:
        written.append(traj)
    meta = replace(meta, figures=tuple(p.name for p in written))
    report = out_dir / REPORT
    atomic_write_text(report, render_report(analyse(frame), meta))
    return [out_dir / SUMMARY, report, *extra, *written]
