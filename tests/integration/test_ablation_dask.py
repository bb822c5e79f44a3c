"""`trisar ablation --dask-scheduler`: a real scheduler and two workers on 127.0.0.1.

The same seeds give the same study as the local pool; a worker killed mid-study costs nothing;
a scheduler killed mid-study stops the study with one clear line, and a local resume completes it.
"""

from __future__ import annotations

import os
import signal
import socket
import subprocess
import sys
import time
from collections.abc import Iterator
from dataclasses import dataclass
from pathlib import Path

import pytest

from tests.records import assert_same_study
from trisar_fleet.contract.free_ports import free_port

pytestmark = [pytest.mark.integration, pytest.mark.timeout(240)]

SEED = 4242
EPISODES = 3  # per variant: 12 episodes, enough for a kill to land mid-study


@dataclass
class Cluster:
    address: str
    scheduler: subprocess.Popen[bytes]
    workers: list[subprocess.Popen[bytes]]


def _spawn(module: str, *args: str, log: Path) -> subprocess.Popen[bytes]:
    with log.open("wb") as f:
        return subprocess.Popen(
            [sys.executable, "-m", module, *args], stdout=f, stderr=subprocess.STDOUT
        )


def _wait_for_workers(address: str, n: int) -> None:
    from distributed import Client

    with Client(address, timeout=30) as client:
        client.wait_for_workers(n, timeout=60)


@pytest.fixture
def cluster(tmp_path: Path) -> Iterator[Cluster]:
    port = free_port(socket.SOCK_STREAM)
    address = f"tcp://127.0.0.1:{port}"
    procs: list[subprocess.Popen[bytes]] = []
    try:
        scheduler = _spawn(
            "distributed.cli.dask_scheduler",
            "--host",
            "127.0.0.1",
            "--port",
            str(port),
            "--no-dashboard",
            log=tmp_path / "scheduler.log",
        )
        procs.append(scheduler)
        workers = []
        for i in range(2):
            worker_port = free_port(socket.SOCK_STREAM)
            workers.append(
                _spawn(
                    "distributed.cli.dask_worker",
                    address,
                    "--nthreads",
                    "1",
                    "--no-nanny",
                    "--no-dashboard",
                    "--host",
                    "127.0.0.1",
                    "--worker-port",
                    str(worker_port),
                    "--local-directory",
                    str(tmp_path / f"worker-{i}"),
                    log=tmp_path / f"worker-{i}.log",
                )
            )
        procs.extend(workers)
        _wait_for_workers(address, 2)
        yield Cluster(address, scheduler, workers)
    finally:
        for p in procs:
            p.kill()
            p.wait(timeout=10)


def _ablation(out: Path, episodes: int, *extra: str) -> list[str]:
    return [
        sys.executable,
        "-m",
        "trisar_gcs.cli.main",
        "ablation",
        "--episodes",
        str(episodes),
        "--backend",
        "kinematic",
        "--seed",
        str(SEED),
        "--out",
        str(out),
        *extra,
    ]


def _run(cmd: list[str]) -> subprocess.CompletedProcess[str]:
    return subprocess.run(cmd, check=False, capture_output=True, text=True, timeout=150)


def _kill_after_first_episode(
    cmd: list[str], out: Path, victim: subprocess.Popen[bytes]
) -> subprocess.CompletedProcess[str]:
    """Run the study and SIGKILL `victim` once the first episode is in the study folder."""
    study = subprocess.Popen(cmd, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    try:
        deadline = time.monotonic() + 60
        episodes = out / "episodes"
        while time.monotonic() < deadline and study.poll() is None:
            if episodes.is_dir() and any(not p.name.startswith(".") for p in episodes.iterdir()):
                break
            time.sleep(0.01)
        os.kill(victim.pid, signal.SIGKILL)
        stdout, stderr = study.communicate(timeout=150)
    finally:
        study.kill()
    return subprocess.CompletedProcess(cmd, study.returncode, stdout, stderr)


@pytest.fixture(scope="module")
def local(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """The same study on the local pool, the reference every Dask run must equal."""
    out = tmp_path_factory.mktemp("local") / "study"
    done = _run(_ablation(out, EPISODES, "--jobs", "2"))
    assert done.returncode == 0, done.stderr
    return out


def test_dask_study_equals_the_local_one(cluster: Cluster, local: Path, tmp_path: Path) -> None:
    dask = tmp_path / "dask"
    done = _run(_ablation(dask, EPISODES, "--dask-scheduler", cluster.address))
    assert done.returncode == 0, done.stderr
    assert "12 run, 0 failed" in done.stdout and "ETA" in done.stderr
    assert_same_study(local, dask)  # summary, records and trajectories, less wall time
    assert not list((dask / "episodes").glob(".tmp-*"))


def test_a_worker_killed_mid_study_costs_no_episode(
    cluster: Cluster, local: Path, tmp_path: Path
) -> None:
    dask = tmp_path / "dask"
    cmd = _ablation(dask, EPISODES, "--dask-scheduler", cluster.address)
    done = _kill_after_first_episode(cmd, dask, cluster.workers[0])
    assert done.returncode == 0, done.stderr
    assert cluster.workers[0].poll() is not None  # it really died mid-study
    assert_same_study(local, dask)


def test_a_lost_scheduler_stops_the_study_resumably(
    cluster: Cluster, local: Path, tmp_path: Path
) -> None:
    out = tmp_path / "study"
    cmd = _ablation(out, EPISODES, "--dask-scheduler", cluster.address)
    done = _kill_after_first_episode(cmd, out, cluster.scheduler)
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
