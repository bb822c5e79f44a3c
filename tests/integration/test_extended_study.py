"""`trisar ablation --design extended` end to end on the kinematic backend, one episode per cell."""

from __future__ import annotations

import csv
import json
import subprocess
import sys
from pathlib import Path

import pytest

from trisar_gcs.experiments.design import EXTENDED_ALLOCATORS, EXTENDED_AVOIDANCE, EXTENDED_CELLS
from trisar_gcs.experiments.seeds import study_jobs

pytestmark = [pytest.mark.integration, pytest.mark.timeout(180), pytest.mark.xdist_group("studies")]

SEED = 77


def _ablation(out: Path, design: str) -> subprocess.CompletedProcess[str]:
    cmd = [sys.executable, "-m", "trisar_gcs.cli.main", "ablation", "--design", design]
    cmd += ["--episodes", "1", "--jobs", "2", "--backend", "kinematic", "--seed", str(SEED)]
    return subprocess.run(
        [*cmd, "--out", str(out)], check=False, capture_output=True, text=True, timeout=150
    )


@pytest.mark.long
def test_an_extended_study_flies_every_cell_and_writes_its_tables(tmp_path: Path) -> None:
    out = tmp_path / "ext"
    done = _ablation(out, "extended")
    assert done.returncode == 0, done.stderr
    with (out / "summary.csv").open(newline="") as f:
        rows = list(csv.DictReader(f))
    pairs = {(r["allocator"], r["avoidance"]) for r in rows}
    assert pairs == {(a, v) for a in EXTENDED_ALLOCATORS for v in EXTENDED_AVOIDANCE}
    assert all(r["completed"] == "True" for r in rows)
    orca = [r for r in rows if r["avoidance"] == "orca"]
    assert len(orca) == 5 and all(r["violations_drone_drone"] == "0" for r in orca)
    text = (out / "extended.md").read_text(encoding="utf-8")
    for heading in ("Every cell", "Does ORCA remove", "against the best found", "Allocation time"):
        assert heading in text
    assert json.loads((out / "study.json").read_text())["design"] == "extended"
    # The paper's four are the extended design's first cells: same names, same seeds.
    paper = {j.name for j in study_jobs(SEED, 1)}
    assert paper <= {j.name for j in study_jobs(SEED, 1, EXTENDED_CELLS)}
    assert paper <= {p.name for p in (out / "episodes").iterdir()}
    # A paper study cannot resume into an extended study's folder.
    refused = _ablation(out, "paper")
    assert refused.returncode != 0 and "design" in refused.stderr
