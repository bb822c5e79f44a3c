"""`trisar ablation` on the JSBSim stack: drone processes reset between episodes, exact repeats."""

from __future__ import annotations

import csv
import json
import subprocess
import sys
from pathlib import Path

import pytest

pytestmark = [pytest.mark.integration, pytest.mark.timeout(300)]


def _study(out: Path) -> list[dict[str, str]]:
    cmd = [
        sys.executable,
        "-m",
        "trisar_gcs.cli.main",
        "ablation",
        "--episodes",
        "1",
        "--jobs",
        "1",
        "--seed",
        "99",
        "--out",
        str(out),
    ]  # default backend: jsbsim
    done = subprocess.run(cmd, check=False, capture_output=True, text=True, timeout=240)
    assert done.returncode == 0, done.stderr[-2000:]
    with (out / "summary.csv").open(newline="") as f:
        return list(csv.DictReader(f))


def test_jsbsim_study_runs_on_reused_fleets_and_repeats_exactly(tmp_path: Path) -> None:
    first = _study(tmp_path / "a")
    assert len(first) == 4 and all(r["completed"] == "True" for r in first)
    records = [json.loads(p.read_text()) for p in (tmp_path / "a" / "episodes").glob("*/*.json")]
    assert {r["backend"] for r in records} == {"jsbsim"}
    assert all(r["start_phase"]["sim_time_s"] > 0 for r in records)  # took off to the ring
    for r in records:  # the worker's records carry their backend's info, as `trisar run`'s do
        info = r["backend_info"]
        assert (info["clock"], info["personality"], info["losses"]) == (
            "lockstep",
            "arducopter",
            [],
        )
        assert info["start_phase"]["steps"] > 0 and info["timing"]["episode_sim_s"] > 0
    second = _study(tmp_path / "b")
    drop = "alloc_time_ms"  # wall time, the only figure allowed to differ
    assert [{k: v for k, v in r.items() if k != drop} for r in second] == [
        {k: v for k, v in r.items() if k != drop} for r in first
    ]
