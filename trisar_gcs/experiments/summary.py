"""summary.csv: one row per episode, built from the episodes' JSON records, written atomically.

Owns the row type and the CSV format; reads record dicts (the episode.json fields of issue 2), so
it needs no episode code. It writes through atomic_files: a reader never sees half a file.
"""

from __future__ import annotations

import csv
import io
from collections.abc import Iterable
from dataclasses import astuple, dataclass, fields
from pathlib import Path
from typing import Any

import pandas as pd

from trisar_gcs.atomic_files import atomic_write_text
from trisar_gcs.experiments.design import CELL_BY_KEY, EXTENDED_CELLS


@dataclass(frozen=True, slots=True)
class SummaryRow:
    """One episode's figures, the columns of summary.csv in order."""

    variant: str
    allocator: str
    avoidance: str
    seed: int
    completed: bool
    steps: int
    path_length_m: float
    energy_pct: float
    violations_drone_drone: int
    violations_drone_obstacle: int
    alloc_time_ms: float
    generations: int


SUMMARY_COLUMNS: tuple[str, ...] = tuple(f.name for f in fields(SummaryRow))


def variant_key(raw: str) -> str:
    """Normalise a record's variant spelling (FULL, no_ga, No-GA, ga+orca, ...) to a cell key."""
    key = raw.strip().lower()
    if "+" not in key:
        key = key.replace("_", "-")
    if key not in CELL_BY_KEY:
        raise ValueError(f"unknown variant {raw!r}; expected one of {sorted(CELL_BY_KEY)}")
    return key


def row_from_record(record: dict[str, Any]) -> SummaryRow:
    """Extract the summary row from one episode.json record (a dict)."""
    violations = record["violations"]
    allocation = record["allocation"]
    key = variant_key(str(record["variant"]))
    return SummaryRow(
        variant=key,
        allocator=CELL_BY_KEY[key].allocator,
        avoidance=CELL_BY_KEY[key].avoidance,
        seed=int(record["seed"]),
        completed=bool(record["completed"]),
        steps=int(record["steps"]),
        path_length_m=float(record["path_length_m"]),
        energy_pct=float(record["energy_pct"]),
        violations_drone_drone=int(violations["drone_drone"]),
        violations_drone_obstacle=int(violations["drone_obstacle"]),
        alloc_time_ms=float(allocation["time_ms"]),
        generations=int(allocation["generations"]),
    )


def _sort_key(row: SummaryRow) -> tuple[int, int]:
    order = [c.key for c in EXTENDED_CELLS].index(row.variant)
    return order, row.seed


def summary_csv(rows: Iterable[SummaryRow]) -> str:
    """Render rows (sorted by variant, then seed) as CSV text with the header."""
    buf = io.StringIO()
    writer = csv.writer(buf, lineterminator="\n")
    writer.writerow(SUMMARY_COLUMNS)
    for row in sorted(rows, key=_sort_key):
        writer.writerow(astuple(row))
    return buf.getvalue()


def write_summary(rows: Iterable[SummaryRow], path: Path) -> None:
    """Write summary.csv atomically."""
    atomic_write_text(path, summary_csv(rows))


def read_summary(path: Path) -> list[SummaryRow]:
    """Read summary.csv back into rows (inverse of write_summary)."""
    with path.open(encoding="utf-8", newline="") as f:
        reader = csv.DictReader(f)
        return [
            SummaryRow(
                variant=r["variant"],
                allocator=r["allocator"],
                avoidance=r["avoidance"],
                seed=int(r["seed"]),
                completed=r["completed"] == "True",
                steps=int(r["steps"]),
                path_length_m=float(r["path_length_m"]),
                energy_pct=float(r["energy_pct"]),
                violations_drone_drone=int(r["violations_drone_drone"]),
                violations_drone_obstacle=int(r["violations_drone_obstacle"]),
                alloc_time_ms=float(r["alloc_time_ms"]),
                generations=int(r["generations"]),
            )
            for r in reader
        ]


def study_frame(rows: Iterable[SummaryRow]) -> pd.DataFrame:
    """Rows as a DataFrame with the paper's repulsion factor (on | off) added."""
    frame = pd.DataFrame(
        [dict(zip(SUMMARY_COLUMNS, astuple(r), strict=True)) for r in rows],
        columns=list(SUMMARY_COLUMNS),
    )
    frame["repulsion"] = [CELL_BY_KEY[v].repulsion for v in frame["variant"]]
    return frame
