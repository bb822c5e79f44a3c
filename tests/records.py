"""Compare what two runs wrote, in full: the one check behind every "same seed, same result" test.

A record is compared field by field less its wall-clock figures, and trajectories.npz array by
array (names, dtypes, shapes, every value, NaN where NaN), so a determinism test cannot pass on a
summary while something underneath differs.
"""

from __future__ import annotations

import csv
import json
from pathlib import Path
from typing import Any

import numpy as np

# The only wall-clock figures a record holds (docs/: the record's `timing` section and the
# allocations' `time_ms`), written out here so a product change cannot widen what is skipped.
WALL_TIME_KEYS = frozenset({"timing", "time_ms"})
SUMMARY_WALL_COLUMNS = frozenset({"alloc_time_ms"})


def without_wall_time(data: Any) -> Any:
    """Return `data` with every WALL_TIME_KEYS entry dropped, at any depth."""
    if isinstance(data, dict):
        return {k: without_wall_time(v) for k, v in data.items() if k not in WALL_TIME_KEYS}
    if isinstance(data, list | tuple):
        return [without_wall_time(v) for v in data]
    return data


def read_json(path: Path) -> Any:
    """Return the parsed JSON file."""
    return json.loads(path.read_text(encoding="utf-8"))


def assert_same_arrays(a: Path, b: Path) -> None:
    """Assert two .npz files hold the same arrays: names, dtypes, shapes and every element."""
    with np.load(a) as fa, np.load(b) as fb:
        assert sorted(fa.files) == sorted(fb.files), f"{a.name}: arrays differ"
        for name in fa.files:
            x, y = fa[name], fb[name]
            assert (x.dtype, x.shape) == (y.dtype, y.shape), f"{a}: {name} dtype or shape"
            nan_ok = x.dtype.kind in "fc"
            assert np.array_equal(x, y, equal_nan=nan_ok), f"{a}: {name} differs"


def assert_same_episode(a: Path, b: Path, *, drop_files: tuple[str, ...] = ()) -> None:
    """Assert two episode folders hold the same record and the same trajectories.

    `drop_files` names entries of the record's `files` map one run wrote and the other was told
    not to (e.g. "plot" for a run with --no-plot).
    """
    records = []
    for folder in (a, b):
        rec = read_json(folder / "episode.json")
        for name in drop_files:
            rec.get("files", {}).pop(name, None)
        records.append(without_wall_time(rec))
    assert records[0] == records[1], f"{a.name}: episode.json differs beyond wall time"
    assert_same_arrays(a / "trajectories.npz", b / "trajectories.npz")


def summary_rows(out: Path) -> list[dict[str, str]]:
    """Return summary.csv's rows less its wall-clock columns."""
    with (out / "summary.csv").open(newline="") as f:
        rows = list(csv.DictReader(f))
    return [{k: v for k, v in r.items() if k not in SUMMARY_WALL_COLUMNS} for r in rows]


def assert_same_study(a: Path, b: Path) -> None:
    """Assert two study folders agree: summary, study.json and every episode in full."""
    assert summary_rows(a) == summary_rows(b)
    assert without_wall_time(read_json(a / "study.json")) == without_wall_time(
        read_json(b / "study.json")
    )
    episodes = sorted(p.name for p in (a / "episodes").iterdir())
    assert episodes and episodes == sorted(p.name for p in (b / "episodes").iterdir())
    for name in episodes:
        assert_same_episode(a / "episodes" / name, b / "episodes" / name)
