"""The study runner's pure parts: seeds from the master seed, the manifest, progress and ETA."""

from __future__ import annotations

import contextlib
import io
import json
from collections.abc import Iterator
from pathlib import Path

import numpy as np
import pytest

from trisar_gcs.episode.fleet import Fleet
from trisar_gcs.episode.kinematic import KinematicFleet
from trisar_gcs.experiments.errors import StudyMismatch
from trisar_gcs.experiments.progress import ProgressBar, clock_text
from trisar_gcs.experiments.runner import (
    StudyConfig,
    is_done,
    prepare_out_dir,
    set_aside_unusable,
)
from trisar_gcs.experiments.seeds import episode_seed, study_jobs
from trisar_gcs.experiments.worker import run_job
from trisar_gcs.mission.scenario import Scenario, default_scenario_path, load_scenario


def test_seeds_derive_from_the_master_seed_and_are_stable() -> None:
    jobs = study_jobs(11, 30)
    assert len(jobs) == 120 and len({j.seed for j in jobs}) == 120
    assert [j.variant for j in jobs[:4]] == ["full", "no-ga", "no-repulsion", "floor"]
    # episode k's seed does not depend on how many episodes are planned
    assert {j.name for j in study_jobs(11, 5)} <= {j.name for j in jobs}
    expected = np.random.SeedSequence(11, spawn_key=(2, 7)).generate_state(1, np.uint64)[0] >> 1
    assert episode_seed(11, 2, 7) == int(expected)
    assert study_jobs(12, 1)[0].seed != jobs[0].seed
    assert all(0 <= j.seed < 2**63 for j in jobs)


def _config(out: Path, seed: int = 1) -> StudyConfig:
    return StudyConfig(Path("m.toml"), out, 2, 1, "kinematic", seed)


def test_manifest_refuses_another_study_and_temp_dirs_are_cleared(tmp_path: Path) -> None:
    prepare_out_dir(_config(tmp_path), "abc")
    stale = tmp_path / "episodes" / ".tmp-full-000-s1-999"
    stale.mkdir()
    (stale / "episode.json").write_text("{half")
    prepare_out_dir(_config(tmp_path), "abc")  # same study: resumes
    assert not stale.exists()
    with pytest.raises(StudyMismatch, match="master_seed"):
        prepare_out_dir(_config(tmp_path, seed=2), "abc")
    with pytest.raises(StudyMismatch, match="scenario_sha256"):
        prepare_out_dir(_config(tmp_path), "other")


def test_an_episode_is_done_only_once_its_record_exists(tmp_path: Path) -> None:
    job = study_jobs(1, 1)[0]
    d = tmp_path / "episodes" / job.name
    d.mkdir(parents=True)
    assert not is_done(tmp_path, job)
    (d / "episode.json").write_text("{}")
    assert is_done(tmp_path, job)


class _Clock:
    def __init__(self) -> None:
        self.t = 100.0

    def __call__(self) -> float:
        return self.t


def test_progress_eta_from_this_runs_pace() -> None:
    clock, out = _Clock(), io.StringIO()
    bar = ProgressBar(total=10, skipped=4, stream=out, clock=clock)
    assert bar.eta_s() is None and "ETA --:--" in bar.line()
    clock.t += 30.0
    bar.advance()
    bar.advance()  # 2 episodes in 30 s, 4 left: 60 s
    assert bar.eta_s() == pytest.approx(60.0)
    assert "6/10 (60 %)" in bar.line() and "ETA 1:00" in bar.line()
    bar.advance(ok=False)  # a failed one is not waited for
    assert bar.eta_s() == pytest.approx(45.0) and "1 failed" in bar.line()
    assert out.getvalue().count("\n") == 3  # not a terminal: one line per finished episode
    assert clock_text(3725) == "1:02:05"


class _FlakyFleets:
    """First episode: a fleet that loses UAV_1 at step 5; afterwards healthy fleets."""

    def __init__(self, scenario: Scenario) -> None:
        self.scenario, self.calls, self.discarded = scenario, 0, 0

    @contextlib.contextmanager
    def episode_fleet(self) -> Iterator[Fleet]:
        self.calls += 1
        failures = {"UAV_1": 5} if self.discarded == 0 else None
        with KinematicFleet.for_scenario(self.scenario, failures=failures) as fleet:
            yield fleet

    def discard(self) -> None:
        self.discarded += 1

    def close(self) -> None:
        """Nothing to release."""


def test_an_episode_losing_a_vehicle_is_rerun_on_a_fresh_fleet(tmp_path: Path) -> None:
    scenario = load_scenario(default_scenario_path())
    job = study_jobs(3, 1)[0]
    (tmp_path / "episodes").mkdir()
    fleets = _FlakyFleets(scenario)
    answer = run_job(
        {"variant": job.variant, "index": 0, "seed": job.seed, "name": job.name},
        scenario,
        fleets,
        "kinematic",
        tmp_path,
    )
    assert answer["ok"] and answer["attempts"] == 2 and fleets.discarded == 1
    record = json.loads((tmp_path / "episodes" / job.name / "episode.json").read_text())
    assert all(v["lost_at_step"] is None for v in record["vehicles"].values())
    assert [p.name for p in (tmp_path / "episodes").iterdir()] == [job.name]  # no temp left


def test_records_that_lost_a_vehicle_are_set_aside_for_a_rerun(tmp_path: Path) -> None:
    good, bad = study_jobs(5, 1)[:2]
    for job, lost in ((good, None), (bad, 12)):
        d = tmp_path / "episodes" / job.name
        d.mkdir(parents=True)
        (d / "episode.json").write_text(json.dumps({"vehicles": {"UAV_1": {"lost_at_step": lost}}}))
    assert set_aside_unusable(tmp_path, [good, bad]) == [bad.name]
    assert is_done(tmp_path, good) and not is_done(tmp_path, bad)
    assert (tmp_path / "episodes" / f".unusable-{bad.name}" / "episode.json").is_file()
