"""`trisar run --backend kinematic`: every variant completes, one seed gives one record."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from tests.records import assert_same_episode
from trisar_gcs.backends import (
    BACKENDS,
    DEFAULT_BACKEND,
    backend,
    launching_backends,
    study_backends,
)
from trisar_gcs.cli.main import EXIT_OK, EXIT_USAGE, main
from trisar_gcs.episode.variants import PAPER_VARIANTS


def _run(tmp: Path, *extra: str) -> dict:
    code = main(["-q", "run", "--backend", "kinematic", "--out", str(tmp), *extra])
    assert code == EXIT_OK
    return json.loads((tmp / "episode.json").read_text())


@pytest.mark.parametrize("variant", PAPER_VARIANTS)
def test_every_variant_runs_to_completion(
    variant: str, tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    rec = _run(tmp_path, "--variant", variant, "--seed", "3", "--no-plot")
    out = capsys.readouterr().out.strip().splitlines()
    assert len(out) == 1 and f"{variant} seed 3" in out[0] and "completed" in out[0]
    assert rec["completed"] and rec["variant"] == variant and rec["seed"] == 3
    assert rec["files"] == {"trajectories": "trajectories.npz"}


def test_two_runs_of_one_seed_write_identical_records(tmp_path: Path) -> None:
    first = _run(tmp_path / "a", "--seed", "9", "--variant", "no-ga")
    second = _run(tmp_path / "b", "--seed", "9", "--variant", "no-ga", "--no-plot")
    assert first["files"].pop("plot") and second["files"] == first["files"]
    assert_same_episode(tmp_path / "a", tmp_path / "b", drop_files=("plot",))
    assert (tmp_path / "a" / "trajectory.png").stat().st_size > 10_000


def test_progress_goes_to_stderr_and_the_summary_to_stdout(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    argv = ["run", "--backend", "kinematic", "--seed", "2", "--out", str(tmp_path), "--no-plot"]
    assert main(argv) == EXIT_OK
    captured = capsys.readouterr()
    assert "targets 8/8" in captured.err and "targets 8/8" not in captured.out


def test_a_bad_scenario_file_is_a_usage_error(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    bad = tmp_path / "bad.toml"
    bad.write_text("name = 3\n")
    args = ["run", "--backend", "kinematic", "--scenario", str(bad), "--out", str(tmp_path / "o")]
    assert main(args) == EXIT_USAGE
    assert "bad.toml" in capsys.readouterr().err
    assert not (tmp_path / "o").exists()


def test_one_backend_registry_serves_run_gcs_and_the_study() -> None:
    assert DEFAULT_BACKEND in launching_backends() and DEFAULT_BACKEND in study_backends()
    assert set(launching_backends()) == {"kinematic", "jsbsim"} == set(study_backends())
    assert [b.name for b in BACKENDS.values() if b.attaches] == ["mavlink"]
    with pytest.raises(ValueError, match="'gazebo' is not one of jsbsim, kinematic, mavlink"):
        backend("gazebo")


def test_a_kinematic_record_carries_its_backend_s_info(tmp_path: Path) -> None:
    assert _run(tmp_path, "--no-plot")["backend_info"] == {}
