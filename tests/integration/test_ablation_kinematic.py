"""`trisar ablation` on the kinematic backend: outputs, determinism, resume after SIGKILL."""

from __future__ import annotations

import csv
import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest

from tests.integration.ablation_cli import kinematic_ablation
from tests.records import assert_same_study
from trisar_gcs.experiments.seeds import study_jobs

pytestmark = [pytest.mark.integration, pytest.mark.timeout(180), pytest.mark.xdist_group("studies")]

SEED = 4242


def _ablation(out: Path, episodes: int, *extra: str) -> list[str]:
    return kinematic_ablation(out, episodes, SEED, "--jobs", "2", *extra)


def _run(cmd: list[str]) -> subprocess.CompletedProcess[str]:
    return subprocess.run(cmd, check=False, capture_output=True, text=True, timeout=120)


def _summary(out: Path) -> list[dict[str, str]]:
    with (out / "summary.csv").open(newline="") as f:
        return list(csv.DictReader(f))


def test_small_study_writes_report_and_figures_and_repeats_exactly(tmp_path: Path) -> None:
    a, b = tmp_path / "a", tmp_path / "b"
    for out in (a, b):
        done = _run(_ablation(out, 2))
        assert done.returncode == 0, done.stderr
        assert "ETA" in done.stderr  # the progress bar
    rows = _summary(a)
    assert len(rows) == 8 and {r["variant"] for r in rows} == {
        "full",
        "no-ga",
        "no-repulsion",
        "floor",
    }
    planned = {(j.variant, str(j.seed)) for j in study_jobs(SEED, 2)}
    assert {(r["variant"], r["seed"]) for r in rows} == planned
    assert_same_study(a, b)  # same command: same summary, records and trajectories
    report = (a / "report.md").read_text()
    for needle in (
        "## Four-variant table",
        "| | paper | 30 |",
        "Welch",
        "Mann-Whitney",
        "interaction",
        "Allocation time",
        "**RQ1",
        "**RQ2",
        "**RQ3",
        "| Violation-steps (drone-drone) | episodes with ≥ 1 violation |",
        "## Drone-obstacle violations (secondary, logged separately)",
    ):
        assert needle in report
    for png in ("boxplots.png", "violations.png", "trajectories.png"):
        assert (a / png).read_bytes()[:4] == b"\x89PNG"


def _children(pid: int) -> list[int]:
    kids = []
    for entry in os.listdir("/proc"):
        if entry.isdigit():
            try:
                stat = Path(f"/proc/{entry}/stat").read_text().rsplit(")", 1)[1].split()
            except OSError:
                continue
            if int(stat[1]) == pid:
                kids.append(int(entry))
    return kids


def _wait_gone(pids: list[int], timeout_s: float) -> list[int]:
    deadline = time.monotonic() + timeout_s
    left = pids
    while left and time.monotonic() < deadline:
        left = [
            p
            for p in left
            if Path(f"/proc/{p}").exists()
            and Path(f"/proc/{p}/stat").read_text().rsplit(")", 1)[1].split()[0] != "Z"
        ]
        time.sleep(0.05)  # polling interval of a bounded wait, not synchronisation
    return left


def _finished(out: Path) -> dict[str, bytes]:
    eps = out / "episodes"
    if not eps.is_dir():
        return {}
    return {
        d.name: (d / "episode.json").read_bytes()
        for d in eps.iterdir()
        if not d.name.startswith(".") and (d / "episode.json").is_file()
    }


def test_sigkill_mid_run_loses_nothing_and_resume_completes(tmp_path: Path) -> None:
    out, episodes = tmp_path / "study", 12
    proc = subprocess.Popen(
        _ablation(out, episodes),
        stdout=subprocess.DEVNULL,
        stderr=subprocess.DEVNULL,
        start_new_session=True,
    )
    try:
        deadline = time.monotonic() + 60
        workers: list[int] = []
        while time.monotonic() < deadline and len(_finished(out)) < 6:
            workers = workers or _children(proc.pid)
            time.sleep(0.02)  # bounded polling for the first records
        assert len(_finished(out)) >= 6 and proc.poll() is None, "runner finished before the kill"
        proc.send_signal(signal.SIGKILL)
        proc.wait(timeout=10)
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.wait(timeout=10)
    assert workers and not _wait_gone(workers, 10.0), "workers outlived the killed runner"
    before = _finished(out)
    planned = {j.name for j in study_jobs(SEED, episodes)}
    assert set(before) <= planned and len(before) < len(planned)
    for name, raw in before.items():  # every finished record is whole, with its trajectories
        assert json.loads(raw)["seed"] == int(name.rsplit("-s", 1)[1])
        with np.load(out / "episodes" / name / "trajectories.npz") as tr:
            assert tr["pos_enu_m"].shape[0] == json.loads(raw)["steps"] + 1

    done = _run(_ablation(out, episodes))
    assert done.returncode == 0, done.stderr
    assert f"{len(before)} already recorded, {len(planned) - len(before)} run" in done.stdout
    after = _finished(out)
    assert set(after) == planned
    assert all(after[n] == raw for n, raw in before.items())  # finished episodes not re-run
    assert not [d for d in (out / "episodes").iterdir() if d.name.startswith(".")]
    rows = _summary(out)
    assert len(rows) == len(planned) and len({(r["variant"], r["seed"]) for r in rows}) == len(rows)


def test_generated_scenario_runs_through_the_study(tmp_path: Path) -> None:
    mission = tmp_path / "asym.toml"
    gen = _run(
        [
            sys.executable,
            "-m",
            "trisar_gcs.cli.main",
            "scenario",
            "generate",
            "--agents",
            "7",
            "--targets",
            "10",
            "--layout",
            "asymmetric",
            "--seed",
            "3",
            "--out",
            str(mission),
        ]
    )
    assert gen.returncode == 0
    out = tmp_path / "study"
    done = _run(_ablation(out, 1, "--scenario", str(mission)))
    assert done.returncode == 0, done.stderr
    rows = _summary(out)
    assert len(rows) == 4
    record = json.loads(next((out / "episodes").glob("full-*/episode.json")).read_text())
    assert len(record["vehicles"]) == 7 and len(record["targets"]) == 10


def test_chaos_run_loses_no_record_and_resume_reruns_exactly_the_faulted(tmp_path: Path) -> None:
    out, episodes = tmp_path / "study", 2
    chaos = _run(_ablation(out, episodes, "--chaos", "0.25", "--episode-timeout", "5"))
    assert chaos.returncode == 1, chaos.stderr  # faulted episodes are failures, said so
    planned = {j.name for j in study_jobs(SEED, episodes)}
    faults = json.loads((out / "study.json").read_text())["chaos"][0]["faults"]
    kinds = {f.split()[0] for f in faults.values()}
    assert kinds == {"kill", "hang"}, faults  # SEED's plan holds one of each
    failures = {p.stem: json.loads(p.read_text()) for p in (out / "failures").glob("*.json")}
    before = _finished(out)
    assert set(before) | set(failures) == planned  # every episode: a record or a reason
    assert set(failures) == set(faults) and not set(before) & set(failures)
    for name, entry in failures.items():
        assert entry["fault"] == faults[name]
        expected = "exit status -9" if faults[name].startswith("kill") else "hung: over"
        assert expected in entry["reason"], entry
    assert len(_summary(out)) == len(before)

    done = _run(_ablation(out, episodes))  # the resume runs without faults
    assert done.returncode == 0, done.stderr
    assert f"{len(before)} already recorded, {len(faults)} run, 0 failed" in done.stdout
    after = _finished(out)
    assert set(after) == planned and all(after[n] == raw for n, raw in before.items())
    assert not list((out / "failures").glob("*.json"))
    assert json.loads((out / "study.json").read_text())["chaos"][0]["faults"] == faults
