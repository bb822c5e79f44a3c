"""`trisar ablation` on the JSBSim stack: fleets reset between episodes, exact repeats on Dask."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import pytest

from tests.dask_cluster import dask_cluster
from tests.records import assert_same_study, summary_rows

pytestmark = [pytest.mark.integration, pytest.mark.timeout(300), pytest.mark.xdist_group("studies")]


def _study(out: Path, *where: str) -> list[dict[str, str]]:
    cmd = [
        sys.executable,
        "-m",
        "trisar_gcs.cli.main",
        "ablation",
        "--episodes",
        "1",
        "--seed",
        "99",
        "--out",
        str(out),
        *where,
    ]  # default backend: jsbsim
    done = subprocess.run(cmd, check=False, capture_output=True, text=True, timeout=240)
    assert done.returncode == 0, done.stderr[-2000:]
    return summary_rows(out)


@pytest.mark.long
def test_jsbsim_study_runs_on_reused_fleets_and_repeats_exactly(tmp_path: Path) -> None:
    first = _study(tmp_path / "a", "--jobs", "1")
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
    with dask_cluster(tmp_path, n_workers=2) as cluster:  # the repeat on two Dask workers' fleets
        second = _study(tmp_path / "b", "--dask-scheduler", cluster.address)
    assert second == first  # less its wall-clock column, as every record below
    assert_same_study(tmp_path / "a", tmp_path / "b")
