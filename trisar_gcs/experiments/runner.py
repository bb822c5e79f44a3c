"""The study runner: 4 variants x n episodes on J long-lived workers, resumable, kill-safe.

Layout of DIR: `study.json` (master seed, scenario and its hash, backend), `episodes/NAME/`
(each episode's record and trajectories, NAME = variant-index-sSEED; a directory appears only
once complete, renamed from `episodes/.tmp-*`), `summary.csv`, `report.md`, the figures, and
`logs/worker-J.log`. Resuming skips every planned episode whose record exists; stale temp dirs
of a killed run are removed. Each worker gets its own fleet name, MAVLink port block and Zenoh
endpoint, so parallel fleets never cross. Every wait is bounded. With `dask_scheduler` set the
same episodes run on a Dask cluster instead (dask_pool.py).
"""

from __future__ import annotations

import contextlib
import json
import logging
import os
import selectors
import shutil
import signal
import subprocess
import sys
import time
import uuid
from collections import deque
from dataclasses import dataclass, field
from pathlib import Path
from typing import IO, Any, TextIO

from trisar_fleet.contract.free_ports import free_mavlink_block
from trisar_fleet.contract.personality import Personality
from trisar_gcs.atomic_files import atomic_write_text
from trisar_gcs.backends import BACKENDS, StudySlot
from trisar_gcs.episode.record import RECORD_NAME, read_record
from trisar_gcs.experiments.chaos import FLEET_FAULTS, WORKER_FAULTS, Fault, chaos_plan
from trisar_gcs.experiments.design import DEFAULT_DESIGN, DESIGNS
from trisar_gcs.experiments.errors import StudyError, StudyMismatch
from trisar_gcs.experiments.failures import clear_failure, record_failure
from trisar_gcs.experiments.progress import ProgressBar
from trisar_gcs.experiments.seeds import EpisodeJob, study_jobs
from trisar_gcs.experiments.summary import SummaryRow, row_from_record, write_summary
from trisar_gcs.experiments.worker import EPISODES_DIR, TMP_PREFIX

logger = logging.getLogger(__name__)

MANIFEST = "study.json"
SUMMARY = "summary.csv"
SHUTDOWN_TIMEOUT_S = 20.0
MAX_RESPAWNS = 3


@dataclass(frozen=True, slots=True)
class StudyConfig:
    """What to run: scenario, output directory, size, parallelism, backend and master seed."""

    scenario_path: Path
    out_dir: Path
    episodes: int
    jobs: int
    backend: str
    master_seed: int
    n_agents: int = 5
    design: str = DEFAULT_DESIGN  # a key of design.DESIGNS
    dask_scheduler: str | None = None  # tcp://HOST:PORT: run the episodes there (dask_pool.py)
    chaos: float = 0.0  # share of the episodes faulted on purpose (chaos.py)
    episode_timeout_s: float | None = None  # None: the backend's limit

    def episode_limit_s(self) -> float:
        """How long one episode may take before its worker is retired as hung."""
        return self.episode_timeout_s or BACKENDS[self.backend].episode_timeout_s


@dataclass(slots=True)
class StudyOutcome:
    """What one invocation did."""

    planned: int
    skipped: int
    ran: int = 0
    failed: list[str] = field(default_factory=list)
    wall_s: float = 0.0


def episode_dir(out_dir: Path, job: EpisodeJob) -> Path:
    """Where an episode's record lives once complete."""
    return out_dir / EPISODES_DIR / job.name


def is_done(out_dir: Path, job: EpisodeJob) -> bool:
    """An episode is done when its renamed directory holds its record."""
    return (episode_dir(out_dir, job) / RECORD_NAME).is_file()


def set_aside_unusable(out_dir: Path, jobs: list[EpisodeJob]) -> list[str]:
    """Move records that lost a vehicle (older runs kept them) to episodes/.unusable-NAME.

    The worker no longer keeps such episodes; this makes a resumed study run them again.
    """
    moved = []
    for job in jobs:
        if is_done(out_dir, job):
            vehicles = read_record(episode_dir(out_dir, job)).get("vehicles", {})
            if any(v.get("lost_at_step") is not None for v in vehicles.values()):
                target = out_dir / EPISODES_DIR / f".unusable-{job.name}"
                shutil.rmtree(target, ignore_errors=True)
                os.rename(episode_dir(out_dir, job), target)
                moved.append(job.name)
    if moved:
        logger.warning("re-running %d episodes that lost a vehicle: %s", len(moved), moved)
    return moved


def prepare_out_dir(
    config: StudyConfig, scenario_sha256: str, faults: dict[str, Fault] | None = None
) -> None:
    """Create DIR, drop a killed run's temp dirs, and write or check the manifest.

    A chaos run appends its share and planned faults to the manifest's `chaos` list.
    """
    episodes = config.out_dir / EPISODES_DIR
    episodes.mkdir(parents=True, exist_ok=True)
    for stale in episodes.glob(f"{TMP_PREFIX}*"):
        shutil.rmtree(stale, ignore_errors=True)
    manifest = {
        "master_seed": config.master_seed,
        "backend": config.backend,
        "scenario_sha256": scenario_sha256,
        "scenario": str(config.scenario_path),
        "design": config.design,
    }
    path = config.out_dir / MANIFEST
    old: dict[str, Any] = {}
    if path.is_file():
        old = json.loads(path.read_text(encoding="utf-8"))
        old.setdefault("design", DEFAULT_DESIGN)  # studies from before designs were paper ones
        for key in ("master_seed", "backend", "scenario_sha256", "design"):
            if old.get(key) != manifest[key]:
                raise StudyMismatch(
                    f"{config.out_dir}: holds a study with {key} = "
                    f"{old.get(key)!r}, not {manifest[key]!r}; use another --out"
                )
    chaos = old.get("chaos", [])
    if config.chaos > 0:
        planned = {name: f.describe() for name, f in sorted((faults or {}).items())}
        chaos = [*chaos, {"share": config.chaos, "faults": planned}]
    if chaos:
        manifest["chaos"] = chaos
    atomic_write_text(path, json.dumps(manifest, indent=2) + "\n")


def collect_rows(out_dir: Path, jobs: list[EpisodeJob]) -> list[SummaryRow]:
    """Summary rows of every planned episode whose record exists."""
    return [
        row_from_record(read_record(episode_dir(out_dir, j))) for j in jobs if is_done(out_dir, j)
    ]


def worker_slot(token: str, index: int, n_agents: int, log_dir: Path, taken: set[int]) -> StudySlot:
    """The fleet study worker `index` flies: its own name, free MAVLink port block and CPUs."""
    port_base = free_mavlink_block(n_agents, Personality.ARDUCOPTER, taken=taken)
    return StudySlot(f"abl{token}j{index}", port_base, log_dir, cpu_offset=index)


def job_message(job: EpisodeJob, fault: Fault | None = None) -> dict[str, Any]:
    """The job as worker.run_job takes it (a local worker reads it as one JSON line)."""
    message: dict[str, Any] = {
        "variant": job.variant,
        "index": job.index,
        "seed": job.seed,
        "name": job.name,
    }
    if fault is not None:
        message["fault"] = {"kind": fault.kind, "at_step": fault.at_step, "vehicle": fault.vehicle}
    return message


class _Worker:
    """One worker subprocess and its line-buffered stdout."""

    def __init__(self, index: int, config: StudyConfig, token: str, taken: set[int]) -> None:
        self.index = index
        log_dir = config.out_dir / "logs"
        log_dir.mkdir(exist_ok=True)
        slot = worker_slot(token, index, config.n_agents, log_dir, taken)
        self.fleet = slot.fleet_name
        self._log: IO[bytes] = (log_dir / f"worker-{index}.log").open("ab")
        cmd = [
            sys.executable,
            "-m",
            "trisar_gcs.experiments.worker",
            "--backend",
            config.backend,
            "--scenario",
            str(config.scenario_path),
            "--out",
            str(config.out_dir),
            "--fleet",
            self.fleet,
            "--port-base",
            str(slot.port_base),
            "--parent-pid",
            str(os.getpid()),
            "--cpu-offset",
            str(slot.cpu_offset),
            "--log-level",
            logging.getLevelName(logging.getLogger().level),
        ]
        self.proc = subprocess.Popen(
            cmd, stdin=subprocess.PIPE, stdout=subprocess.PIPE, stderr=self._log, bufsize=0
        )
        self._buf = b""
        self.ready = False
        self.job: EpisodeJob | None = None
        self.since = time.monotonic()

    def send(self, job: EpisodeJob, fault: Fault | None = None) -> None:
        """Hand the worker one episode."""
        line = json.dumps(job_message(job, fault)) + "\n"
        assert self.proc.stdin is not None
        self.proc.stdin.write(line.encode())
        self.job, self.since = job, time.monotonic()

    def read_lines(self) -> list[dict[str, Any]]:
        """Drain what the worker wrote; return its complete JSON lines."""
        assert self.proc.stdout is not None
        chunk = os.read(self.proc.stdout.fileno(), 65536)
        if not chunk:
            return [{"eof": True}]
        self._buf += chunk
        *lines, self._buf = self._buf.split(b"\n")
        return [json.loads(x) for x in lines if x.strip()]

    def stop(self, timeout_s: float = SHUTDOWN_TIMEOUT_S) -> None:
        """EOF, then terminate, then kill; always reaps and closes."""
        try:
            if self.proc.stdin and not self.proc.stdin.closed:
                self.proc.stdin.close()
        except OSError:
            logger.debug("worker %d stdin already closed", self.index)
        for action in (None, self.proc.terminate, self.proc.kill):
            if action is not None:
                action()
            try:
                self.proc.wait(timeout=timeout_s)
                break
            except subprocess.TimeoutExpired:
                continue
        if self.proc.stdout:
            self.proc.stdout.close()
        self._log.close()


class _Pool:
    """J workers, each with a fixed share of the jobs, and the replacement of any that dies.

    Worker j runs todo[j::J] in order (no work stealing), so which fleet flies which episode, and
    after which others, never depends on the machine's timing.
    """

    def __init__(
        self,
        config: StudyConfig,
        todo: list[EpisodeJob],
        bar: ProgressBar,
        on_done: Any,
        faults: dict[str, Fault] | None = None,
    ) -> None:
        self._config, self._bar, self._on_done = config, bar, on_done
        self._faults = faults or {}
        n = max(1, min(config.jobs, len(todo)))
        self._queues = {j: deque(todo[j::n]) for j in range(n)}
        self._token = uuid.uuid4().hex[:6]
        self._taken: set[int] = set()
        self._sel = selectors.DefaultSelector()
        self._workers: list[_Worker] = []
        self._respawns = 0
        self.ran, self.failed = 0, []  # type: ignore[var-annotated]

    def _spawn(self, index: int) -> _Worker:
        w = _Worker(index, self._config, self._token, self._taken)
        assert w.proc.stdout is not None
        self._sel.register(w.proc.stdout, selectors.EVENT_READ, w)
        return w

    def _failed(self, job: EpisodeJob, reason: str) -> None:
        """Count the episode as failed and leave its reason in the study folder."""
        logger.warning("episode %s failed: %s", job.name, reason)
        fault = self._faults.get(job.name)
        record_failure(self._config.out_dir, job.name, reason, fault and fault.describe())
        self.failed.append(job.name)
        self._bar.advance(ok=False)

    def _retire(self, w: _Worker, why: str) -> None:
        assert w.proc.stdout is not None
        self._sel.unregister(w.proc.stdout)
        w.stop(timeout_s=5.0)
        if w.job is not None:
            self._failed(w.job, f"worker {w.index} {why} (exit status {w.proc.returncode})")
        self._workers.remove(w)
        self._respawns += 1
        if self._queues[w.index] and self._respawns <= MAX_RESPAWNS * self._config.jobs:
            self._workers.append(self._spawn(w.index))

    def _handle(self, w: _Worker, msg: dict[str, Any]) -> None:
        if msg.get("eof"):
            self._retire(w, "exited")
            return
        if msg.get("ready"):
            w.ready = True
        elif w.job is not None:
            if msg["ok"]:
                self.ran += 1
                clear_failure(self._config.out_dir, w.job.name)
                self._on_done()
                self._bar.advance(ok=True)
            else:
                self._failed(w.job, str(msg["error"]))
            w.job = None
        queue = self._queues[w.index]
        if w.ready and w.job is None and queue:
            job = queue.popleft()
            w.send(job, self._faults.get(job.name))

    def _check_timeouts(self) -> None:
        now = time.monotonic()
        ready_s = BACKENDS[self._config.backend].ready_timeout_s
        episode_s = self._config.episode_limit_s()
        for w in list(self._workers):
            if not w.ready and now - w.since > ready_s:
                self._retire(w, f"not ready after {ready_s:.0f} s")
            elif w.job is not None and now - w.since > episode_s:
                _wake_to_terminate(w.proc)
                self._retire(w, f"hung: over the episode limit of {episode_s:g} s")

    def run(self) -> None:
        """Dispatch every job; returns when the queue is empty and no worker is busy."""
        self._workers = [self._spawn(j) for j in self._queues]
        try:
            while self._workers and any(w.job or self._queues[w.index] for w in self._workers):
                for key, _ in self._sel.select(timeout=1.0):
                    w = key.data
                    for msg in w.read_lines():
                        if w in self._workers:
                            self._handle(w, msg)
                self._check_timeouts()
                self._bar.draw()
            left = sum(len(q) for q in self._queues.values())
            if left:
                raise StudyError(
                    f"{left} episodes not run: workers kept failing "
                    f"(see {self._config.out_dir / 'logs'})"
                )
        finally:
            for w in self._workers:
                w.stop()
            self._sel.close()


def _wake_to_terminate(proc: subprocess.Popen[bytes]) -> None:
    """SIGTERM a hung worker, then SIGCONT it in case it is stopped, so it exits with its fleet
    closed and its half episode left in a temp dir (not finished into place)."""
    proc.terminate()
    with contextlib.suppress(ProcessLookupError):
        os.kill(proc.pid, signal.SIGCONT)


def run_study(
    config: StudyConfig, scenario_sha256: str, stream: TextIO = sys.stderr
) -> StudyOutcome:
    """Run (or resume) the study's episodes and keep summary.csv current; no report here."""
    t0 = time.monotonic()
    jobs = study_jobs(config.master_seed, config.episodes, DESIGNS[config.design])
    kinds = WORKER_FAULTS + (FLEET_FAULTS if BACKENDS[config.backend].fleet_faults else ())
    plan = chaos_plan(config.master_seed, config.chaos, jobs, kinds, config.n_agents)
    faults = {
        name: fault
        for name, fault in plan.items()
        if not (config.out_dir / EPISODES_DIR / name / RECORD_NAME).is_file()
    }
    prepare_out_dir(config, scenario_sha256, faults)
    set_aside_unusable(config.out_dir, jobs)
    todo = [j for j in jobs if not is_done(config.out_dir, j)]
    for job in jobs:
        if is_done(config.out_dir, job):  # e.g. a hung worker finished it while being retired
            clear_failure(config.out_dir, job.name)
    outcome = StudyOutcome(planned=len(jobs), skipped=len(jobs) - len(todo))
    summary = config.out_dir / SUMMARY

    def refresh_summary() -> None:
        write_summary(collect_rows(config.out_dir, jobs), summary)

    bar = ProgressBar(len(jobs), outcome.skipped, stream)
    bar.draw(force=True)
    if todo:
        pool: Any = _Pool(config, todo, bar, refresh_summary, faults)
        if config.dask_scheduler:  # imports dask only when asked for
            from trisar_gcs.experiments.dask_pool import DaskPool

            pool = DaskPool(config, todo, bar, refresh_summary)
        try:
            pool.run()
        finally:
            bar.close()
            outcome.ran, outcome.failed = pool.ran, pool.failed
    refresh_summary()
    outcome.wall_s = time.monotonic() - t0
    return outcome
