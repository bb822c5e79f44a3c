"""`trisar ablation --dask-scheduler`: a real scheduler and two workers on 127.0.0.1.

The same seeds give the same study as the local pool, across a Ctrl-C (which closes every
worker's fleet) and a resume; a worker killed mid-study costs nothing; a scheduler killed
mid-study stops the study with one clear line, and a local resume completes it.
"""

from __future__ import annotations

import os
import signal
import subprocess
import time
from collections.abc import Iterator
from pathlib import Path

import pytest

from tests.dask_cluster import Cluster, dask_cluster
from tests.integration.ablation_cli import kinematic_ablation
from tests.records import assert_same_study
from trisar_gcs.cli.main import EXIT_INTERRUPTED

pytestmark = [pytest.mark.integration, pytest.mark.timeout(240)]

SEED = 4242
EPISODES = 3  # per variant: 12 episodes, enough for a kill to land mid-study
CTRL_C_ATTEMPTS = 3


@pytest.fixture
def cluster(tmp_path: Path) -> Iterator[Cluster]:
    with dask_cluster(tmp_path) as running:
        yield running


def _ablation(out: Path, episodes: int, *extra: str) -> list[str]:
    return kinematic_ablation(out, episodes, SEED, *extra)


# Dask's own knob for how long the client waits to (re)connect: 30 s by default, short here
ENV = {**os.environ, "DASK_DISTRIBUTED__COMM__TIMEOUTS__CONNECT": "5s"}
RUN_TIMEOUT_S = 150.0


def _run(cmd: list[str], cluster: Cluster | None = None) -> subprocess.CompletedProcess[str]:
    """Run a study; one that hangs fails the test with its own and the cluster's last words."""
    try:
        return subprocess.run(
            cmd, check=False, capture_output=True, text=True, timeout=RUN_TIMEOUT_S, env=ENV
        )
    except subprocess.TimeoutExpired as exc:
        raw = exc.stderr or b""  # what it wrote so far, as bytes even with text=True
        stderr = raw.decode(errors="replace") if isinstance(raw, bytes) else raw
        logs = cluster.log_tails() if cluster is not None else ""
        pytest.fail(f"study still running after {RUN_TIMEOUT_S:.0f} s\n{stderr[-2000:]}\n{logs}")


def _signal_after_first_episode(
    cmd: list[str],
    out: Path,
    victim: subprocess.Popen[bytes] | None,
    sig: signal.Signals = signal.SIGKILL,
) -> subprocess.CompletedProcess[str]:
    """Run the study and send `sig` to `victim` (None: the study) once an episode is recorded."""
    study = subprocess.Popen(
        cmd, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, env=ENV
    )
    try:
        deadline = time.monotonic() + 60
        episodes = out / "episodes"
        while time.monotonic() < deadline and study.poll() is None:
            if episodes.is_dir() and any(not p.name.startswith(".") for p in episodes.iterdir()):
                break
            time.sleep(0.01)
        os.kill(study.pid if victim is None else victim.pid, sig)
        stdout, stderr = study.communicate(timeout=150)
    finally:
        study.kill()
    return subprocess.CompletedProcess(cmd, study.returncode, stdout, stderr)


def _study_plugins(address: str) -> list[str]:
    """The study plugins (each holding a fleet) still registered on the cluster's workers."""
    from distributed import Client

    with Client(address, timeout=30) as client:
        names = client.run(lambda dask_worker: list(dask_worker.plugins))
    return [n for worker in names.values() for n in worker if n.startswith("trisar-study-")]


@pytest.fixture(scope="module")
def local(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """The same study on the local pool, the reference every Dask run must equal."""
    out = tmp_path_factory.mktemp("local") / "study"
    done = _run(_ablation(out, EPISODES, "--jobs", "2"))
    assert done.returncode == 0, done.stderr
    return out


def _interrupted_study(cluster: Cluster, tmp_path: Path) -> tuple[Path, list[str]]:
    """Ctrl-C a Dask study once its first episode is recorded; return its output and command.

    Both workers compute from the start, so the other episodes can all land within a few
    milliseconds of the first; a test process slow to react (the suite runs four) may send the
    signal only after the study ended, whole (exit 0). Such a try shows nothing: a fresh one.
    """
    for attempt in range(1, CTRL_C_ATTEMPTS + 1):
        out = tmp_path / f"dask{attempt}"
        cmd = _ablation(out, EPISODES, "--dask-scheduler", cluster.address)
        done = _signal_after_first_episode(cmd, out, None, signal.SIGINT)
        if done.returncode != 0:
            assert done.returncode == EXIT_INTERRUPTED, done.stderr[-2000:]
            return out, cmd
    pytest.fail(f"the study ended before its Ctrl-C landed, {CTRL_C_ATTEMPTS} times in a row")


def test_dask_study_equals_the_local_one_across_a_ctrl_c(
    cluster: Cluster, local: Path, tmp_path: Path
) -> None:
    dask, cmd = _interrupted_study(cluster, tmp_path)
    assert _study_plugins(cluster.address) == []  # every worker closed its fleet
    kept = [p for p in (dask / "episodes").iterdir() if not p.name.startswith(".")]
    resumed = _run(cmd, cluster)
    assert resumed.returncode == 0, resumed.stderr
    assert f"{len(kept)} already recorded, {12 - len(kept)} run, 0 failed" in resumed.stdout
    assert "ETA" in resumed.stderr
    assert_same_study(local, dask)  # summary, records and trajectories, less wall time
    assert not list((dask / "episodes").glob(".tmp-*"))
    assert _study_plugins(cluster.address) == []


def test_a_worker_killed_mid_study_costs_no_episode(
    cluster: Cluster, local: Path, tmp_path: Path
) -> None:
    dask = tmp_path / "dask"
    cmd = _ablation(dask, EPISODES, "--dask-scheduler", cluster.address)
    done = _signal_after_first_episode(cmd, dask, cluster.workers[0])
    assert done.returncode == 0, done.stderr
    assert cluster.workers[0].poll() is not None  # it really died mid-study
    assert_same_study(local, dask)


def test_a_lost_scheduler_stops_the_study_resumably(
    cluster: Cluster, local: Path, tmp_path: Path
) -> None:
    out = tmp_path / "study"
    cmd = _ablation(out, EPISODES, "--dask-scheduler", cluster.address)
    done = _signal_after_first_episode(cmd, out, cluster.scheduler)
    assert done.returncode == 1
    errors = [line for line in done.stderr.splitlines() if line.startswith("trisar ablation:")]
    assert len(errors) == 1 and "lost the Dask scheduler" in errors[0], done.stderr[-2000:]
    assert "Traceback" not in done.stderr, done.stderr
    kept = [p for p in (out / "episodes").iterdir() if not p.name.startswith(".")]
    assert 1 <= len(kept) < 12
    resumed = _run(_ablation(out, EPISODES, "--jobs", "2"))  # locally: no cluster needed
    assert resumed.returncode == 0, resumed.stderr
    assert f"{len(kept)} already recorded" in resumed.stdout
    assert_same_study(local, out)
