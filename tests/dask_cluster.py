"""A real Dask cluster on 127.0.0.1 for the study tests: one scheduler, N workers, explicit ports.

Workers run without a nanny (one process each, so a test can kill one mid-study) and with one
thread, as docs/dask.md says to run them. Everything started is stopped on the way out: workers
first with SIGTERM (so their fleets close) while the scheduler lives, then SIGKILL for whatever
is left.
"""

from __future__ import annotations

import contextlib
import socket
import subprocess
import sys
from collections.abc import Iterator
from dataclasses import dataclass
from pathlib import Path

from trisar_fleet.contract.free_ports import free_port

STOP_TIMEOUT_S = 15.0


@dataclass
class Cluster:
    address: str
    scheduler: subprocess.Popen[bytes]
    workers: list[subprocess.Popen[bytes]]
    log_dir: Path

    def log_tails(self, chars: int = 1500) -> str:
        """The end of the scheduler's and each worker's log, for a failure's message."""
        logs = sorted(self.log_dir.glob("*.log"))
        return "\n".join(f"--- {p.name}:\n{p.read_text(errors='replace')[-chars:]}" for p in logs)


def _spawn(module: str, *args: str, log: Path) -> subprocess.Popen[bytes]:
    with log.open("wb") as f:
        return subprocess.Popen(
            [sys.executable, "-m", module, *args], stdout=f, stderr=subprocess.STDOUT
        )


def _stop(proc: subprocess.Popen[bytes], *, gently: bool) -> None:
    if proc.poll() is None and gently:
        proc.terminate()
        try:
            proc.wait(timeout=STOP_TIMEOUT_S)
        except subprocess.TimeoutExpired:
            proc.kill()
    proc.kill()
    proc.wait(timeout=STOP_TIMEOUT_S)


def _wait_for_workers(address: str, n: int) -> None:
    from distributed import Client

    with Client(address, timeout=30) as client:
        client.wait_for_workers(n, timeout=60)


@contextlib.contextmanager
def dask_cluster(log_dir: Path, n_workers: int = 2) -> Iterator[Cluster]:
    """Start a scheduler and n workers, logs in log_dir; stop them all on exit."""
    port = free_port(socket.SOCK_STREAM)
    address = f"tcp://127.0.0.1:{port}"
    sched_args = ("--host", "127.0.0.1", "--port", str(port), "--no-dashboard")
    scheduler = _spawn("distributed.cli.dask_scheduler", *sched_args, log=log_dir / "sched.log")
    workers: list[subprocess.Popen[bytes]] = []
    try:
        for i in range(n_workers):
            args = (
                address,
                *("--nthreads", "1", "--no-nanny", "--no-dashboard", "--host", "127.0.0.1"),
                *("--worker-port", str(free_port(socket.SOCK_STREAM))),
                *("--local-directory", str(log_dir / f"worker-{i}")),
            )
            workers.append(
                _spawn("distributed.cli.dask_worker", *args, log=log_dir / f"worker-{i}.log")
            )
        _wait_for_workers(address, n_workers)
        yield Cluster(address, scheduler, workers, log_dir)
    finally:
        gently = scheduler.poll() is None  # a worker without its scheduler hangs in closing
        for proc in [*workers, scheduler]:
            _stop(proc, gently=gently)
